#pragma once
// The indices i in [0, n) with keep(i), in ascending order, found by all
// threads: each counts its static share, the shares are offset by a prefix
// sum, and each writes its own. No serial pass over n (no serial
// section that grows with N), and the result does not depend on the thread
// count. A run on one thread is one pass (team.hpp).
#include <omp.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "team.hpp"

namespace sphdisc {

namespace filter_detail {

// f(i) for each i in [lo, hi) with key[i] == value, ascending. 32 keys are
// tested at a time by word compares (a zero byte of key ^ value), so a pass
// where few match reads a byte per index and branches once per 32.
template <class F>
inline void each_keyed(const signed char* key, signed char value, std::size_t lo, std::size_t hi, F&& f) {
  constexpr std::uint64_t kOnes = 0x0101010101010101ull, kHighs = 0x8080808080808080ull;
  const std::uint64_t pattern = kOnes * static_cast<unsigned char>(value);
  // Nonzero exactly where some byte of w is zero (Mycroft's test).
  auto any_zero = [](std::uint64_t w) { return (w - kOnes) & ~w & kHighs; };
  std::size_t i = lo;
  for (; i + 32 <= hi; i += 32) {
    std::uint64_t w[4];
    std::memcpy(w, key + i, 32);
    if ((any_zero(w[0] ^ pattern) | any_zero(w[1] ^ pattern) | any_zero(w[2] ^ pattern) |
         any_zero(w[3] ^ pattern)) == 0)
      continue;
    for (std::size_t k = i; k < i + 32; ++k)
      if (key[k] == value) f(k);
  }
  for (; i < hi; ++i)
    if (key[i] == value) f(i);
}

// The filter over ranges: each(lo, hi, f) calls f(i) for the kept i in
// [lo, hi), ascending.
template <class Each>
void filter(std::size_t n, Each&& each, std::vector<std::size_t>& out) {
  if (!team_runs(n)) {
    out.clear();
    each(0, n, [&](std::size_t i) { out.push_back(i); });
    return;
  }
  std::vector<std::size_t> offset(static_cast<std::size_t>(omp_get_max_threads()) + 1, 0);
  if (team_held()) {  // the same shares, as two loops of the held team (team.hpp)
    const std::size_t T = offset.size() - 1;
    team_for(T, [&](std::size_t t) {
      std::size_t count = 0;
      each(n * t / T, n * (t + 1) / T, [&](std::size_t) { ++count; });
      offset[t + 1] = count;
    }, 1);
    for (std::size_t k = 0; k < T; ++k) offset[k + 1] += offset[k];
    out.resize(offset[T]);
    team_for(T, [&](std::size_t t) {
      std::size_t w = offset[t];
      each(n * t / T, n * (t + 1) / T, [&](std::size_t i) { out[w++] = i; });
    }, 1);
    return;
  }
#pragma omp parallel
  {
    const std::size_t T = static_cast<std::size_t>(omp_get_num_threads());
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t lo = n * t / T, hi = n * (t + 1) / T;
    std::size_t count = 0;
    each(lo, hi, [&](std::size_t) { ++count; });
    offset[t + 1] = count;
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t k = 0; k < T; ++k) offset[k + 1] += offset[k];
      out.resize(offset[T]);
    }
    std::size_t w = offset[t];
    each(lo, hi, [&](std::size_t i) { out[w++] = i; });
  }
}

}  // namespace filter_detail

template <class Keep>
void parallel_filter(std::size_t n, Keep&& keep, std::vector<std::size_t>& out) {
  filter_detail::filter(n, [&](std::size_t lo, std::size_t hi, auto&& f) {
    for (std::size_t i = lo; i < hi; ++i)
      if (keep(i)) f(i);
  }, out);
}

// The same for the indices with key[i] == value and keep(i): keep is asked
// only where the key matches, and the keys are read a word at a time (a
// byte per particle tested first, e.g. the block steps' list of those due).
template <class Keep>
void parallel_filter(const signed char* key, signed char value, std::size_t n, Keep&& keep,
                     std::vector<std::size_t>& out) {
  filter_detail::filter(n, [&](std::size_t lo, std::size_t hi, auto&& f) {
    filter_detail::each_keyed(key, value, lo, hi, [&](std::size_t i) {
      if (keep(i)) f(i);
    });
  }, out);
}

}  // namespace sphdisc
