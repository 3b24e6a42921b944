#pragma once
// One choice of vector instructions for the whole process: the widest the CPU has (AVX-512 F+VL,
// else AVX2, else none), unless the environment variable SHEARCELL_SIMD (or its older name
// SHEARCELL_PAIR_KERNEL) = scalar | avx2 | avx512 names another, for comparisons. Every kernel with
// a vector path (the engine's pair scan and shell search, the widths table's sweep) asks simd();
// each does the scalar reference's IEEE operations in the same order, so the choice never changes
// a result (docs/architecture.md).
#include <string_view>

namespace shearcell {

enum class Simd { scalar, avx2, avx512 };

namespace simd_detail {
Simd initial();  // from the CPU and the environment (simd.cpp)
// The process's choice, made on the first call; inline, so a kernel's dispatch costs a load.
inline Simd& choice() {
  static Simd s = initial();
  return s;
}
}  // namespace simd_detail
// The instructions in use; an unknown name in the environment, or one the CPU lacks, throws
// InputError on the first call rather than falling back silently. Inline: kernels ask per call.
inline Simd simd() { return simd_detail::choice(); }
// For the rest of the process (tests compare whole runs with each); InputError if the CPU lacks it.
void set_simd(Simd choice);
bool cpu_has(Simd choice);
std::string_view simd_name(Simd choice);

}  // namespace shearcell
