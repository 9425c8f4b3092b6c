#pragma once
// Fingerprints of text: the scenario hash of policy files and the input hashes of sweep runs.

#include <cstdint>
#include <string>
#include <string_view>

namespace wcs {

/// The offset basis of 64-bit FNV-1a.
inline constexpr std::uint64_t kFnv1a64Basis = 0xcbf29ce484222325ULL;

/// 64-bit FNV-1a of the bytes of `text` (Fowler, Noll and Vo): h = basis, then for every byte b,
/// h = (h xor b) * 0x100000001b3 mod 2^64. With the standard basis (the default), "a" gives
/// 0xaf63dc4c8601ec8c. A fingerprint, not a security hash.
std::uint64_t Fnv1a64(std::string_view text, std::uint64_t basis = kFnv1a64Basis);

/// Fnv1a64(text, basis) as 16 lower-case hexadecimal digits, e.g. "af63dc4c8601ec8c" for "a".
std::string Fnv1a64Hex(std::string_view text, std::uint64_t basis = kFnv1a64Basis);

}  // namespace wcs
