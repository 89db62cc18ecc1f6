// The properties the fuzz targets check, shared by the libFuzzer entry points (fuzz_spec.cpp,
// fuzz_mie.cpp, built with -DWEFT_FUZZ=ON and clang) and by the plain corpus replay test
// (corpus_replay_test.cpp, part of the normal suite), so CI checks the same properties without clang.
//
// Each Check* takes arbitrary bytes and returns Ok when the code under test behaved: either it
// rejected the input with a clean INVALID_ARGUMENT whose message is one line of the form
// "field: why" (the field a JSON path), or it accepted it and every value it produced is finite and inside its documented
// range. Any other outcome is an Internal status that says which property broke (the fuzzer turns
// it into a crash so libFuzzer saves the input). A crash, hang or sanitizer report inside the code
// under test is found by the fuzzer itself.
// Thread safety: pure functions of their input.
#pragma once

#include <complex>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/status.h"
#include "core/mie/mie.h"

namespace weft::fuzz {

// Inputs longer than this are ignored (both the fuzzer and the replay use it).
inline constexpr size_t kMaxSpecBytes = 8192;

// A JSON job spec (JobSpec -> ThreadJob, with the medium's per-band optics and the thread tracer's
// phase tables built) or, if it is not a JobSpec, a medium document (Medium -> per-band optics).
Status CheckSpecInput(std::string_view data);

// Text "n k x [mu ...]": up to 3 + 8 numbers parsed with strtod (so "inf", "nan", "1e-300", hex
// floats are all reachable). Mie efficiencies for m = n + ik at size parameter x must be a clean
// error or satisfy 0 <= Q_sca <= Q_ext, Q_abs >= 0, Q_back >= 0, |g| <= 1, finite S1, S2 and a
// non-negative phase function at each mu (clamped to [-1, 1]), and the optical theorem
// Q_ext = 4 Re S(0) / x^2 where the series is accurate. Fewer than 3 numbers: nothing to check (Ok).
Status CheckMieInput(std::string_view data);

// The pieces, exposed so tests can show each property can fail.
// A rejection must be INVALID_ARGUMENT (or RESOURCE_EXHAUSTED for a size limit), one line, and an
// INVALID_ARGUMENT message must read "field: why", the field starting like a path ([A-Za-z_]).
Status CheckRejection(const Status& st, const std::string& stage);
// The bounds on a computed Mie result (mus: the angles r was computed at, the last one mu = 1).
Status CheckMieOutput(std::complex<double> m, double x, const std::vector<double>& mus,
                      const mie::MieAngular& r);

}  // namespace weft::fuzz
