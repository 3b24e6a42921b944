#include "core/simd.hpp"

#include <cstdlib>
#include <string>

#include "core/error.hpp"

namespace shearcell {

Simd simd_detail::initial() {
  for (const char* var : {"SHEARCELL_SIMD", "SHEARCELL_PAIR_KERNEL"}) {
    const char* env = std::getenv(var);
    if (!env || !*env) continue;
    const std::string_view name(env);
    Simd s;
    if (name == "scalar") s = Simd::scalar;
    else if (name == "avx2") s = Simd::avx2;
    else if (name == "avx512") s = Simd::avx512;
    else throw InputError(std::string(var) + " = '" + std::string(name.substr(0, 40)) + "': must be scalar, avx2 or avx512");
    if (!cpu_has(s)) throw InputError(std::string(var) + " = " + std::string(name) + ": this CPU lacks its instructions");
    return s;
  }
  if (cpu_has(Simd::avx512)) return Simd::avx512;
  return cpu_has(Simd::avx2) ? Simd::avx2 : Simd::scalar;
}



bool cpu_has(Simd choice) {
  switch (choice) {
    case Simd::scalar: return true;
#if defined(__x86_64__)
    case Simd::avx2: return __builtin_cpu_supports("avx2");
    case Simd::avx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl");
#else
    case Simd::avx2:
    case Simd::avx512: return false;
#endif
  }
  return false;
}

void set_simd(Simd choice) {
  if (!cpu_has(choice)) throw InputError("vector instructions " + std::string(simd_name(choice)) + ": this CPU lacks them");
  simd_detail::choice() = choice;
}

std::string_view simd_name(Simd choice) {
  switch (choice) {
    case Simd::scalar: return "scalar";
    case Simd::avx2: return "avx2";
    case Simd::avx512: return "avx512";
  }
  return "?";
}

}  // namespace shearcell
