#pragma once
// SHA-256 as hex (internal to the store), from OpenSSL's libcrypto.
#include <fmt/format.h>
#include <openssl/sha.h>

#include <string>

namespace granular::store::detail {

/// The SHA-256 of `text` as 64 lower-case hex digits.
inline std::string sha256_hex(const std::string& text) {
  unsigned char digest[SHA256_DIGEST_LENGTH];
  SHA256(reinterpret_cast<const unsigned char*>(text.data()), text.size(), digest);
  std::string hex;
  for (unsigned char byte : digest) hex += fmt::format("{:02x}", byte);
  return hex;
}

}  // namespace granular::store::detail
