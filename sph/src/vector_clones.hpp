#pragma once
// SPHDISC_VECTOR_CLONES on a hot loop over blocks of pairs: GCC compiles the
// function three times, for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) and the
// baseline (SSE2), and the loader picks the widest the CPU has, once at
// start-up (an ifunc). The portable binary so runs the pair loops at the
// machine's vector width. The library is compiled with -ffp-contract=off
// (sph/CMakeLists.txt), so no clone fuses a*b+c into an FMA; add, multiply,
// divide and sqrt are correctly rounded in every width, and the sums are
// added in one order in all three: the clones give the same bits.
// Elsewhere (another compiler or CPU family, the native build, which is
// compiled for one CPU anyway) it is nothing.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(SPHDISC_NATIVE_BUILD)
#define SPHDISC_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define SPHDISC_VECTOR_CLONES
#endif
