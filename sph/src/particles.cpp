#include "sphdisc/particles.hpp"

#include <type_traits>

namespace sphdisc {

void Particles::resize(std::size_t n) {
#define SPHDISC_RESIZE(type, name, ...) name.resize(n);
  SPHDISC_PARTICLE_FIELDS(SPHDISC_RESIZE)
#undef SPHDISC_RESIZE
}

std::size_t Particles::append() {
  const std::size_t i = size();
#define SPHDISC_APPEND(type, name, ...) name.push_back(type{});
  SPHDISC_PARTICLE_FIELDS(SPHDISC_APPEND)
#undef SPHDISC_APPEND
  return i;
}

namespace {
template <class T>
void compact_field(std::vector<T>& v, const std::vector<char>& keep) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < v.size(); ++i)
    if (keep[i]) v[k++] = v[i];
  v.resize(k);
}
template <class T>
void permute_field(std::vector<T>& v, const std::vector<std::size_t>& order, std::vector<T>& tmp) {
  tmp.resize(v.size());
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < order.size(); ++i) tmp[i] = v[order[i]];
  v.swap(tmp);
}
}  // namespace

void Particles::compact(const std::vector<char>& keep) {
#define SPHDISC_COMPACT(type, name, ...) compact_field(name, keep);
  SPHDISC_PARTICLE_FIELDS(SPHDISC_COMPACT)
#undef SPHDISC_COMPACT
}

void Particles::permute(const std::vector<std::size_t>& order) {
  std::vector<double> tmp_d;
  std::vector<std::uint64_t> tmp_u;
  auto pick = [&](auto& v) -> auto& {
    if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::vector<double>>) return tmp_d;
    else return tmp_u;
  };
#define SPHDISC_PERMUTE(type, name, ...) permute_field(name, order, pick(name));
  SPHDISC_PARTICLE_FIELDS(SPHDISC_PERMUTE)
#undef SPHDISC_PERMUTE
}

std::size_t Particles::bytes_per_particle() {
  std::size_t b = 0;
#define SPHDISC_BYTES(type, name, ...) b += sizeof(type);
  SPHDISC_PARTICLE_FIELDS(SPHDISC_BYTES)
#undef SPHDISC_BYTES
  return b;
}

}  // namespace sphdisc
