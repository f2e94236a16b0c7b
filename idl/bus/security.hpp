#pragma once
// DDS-Security for a participant: the files deploy/security/make-certs.sh writes, checked
// with OpenSSL before Fast DDS sees them (so a missing, expired or foreign certificate is
// one clear error line), and turned into the Fast DDS builtin plugins' properties
// (PKI-DH authentication, Access-Permissions, AES-GCM-GMAC encryption).
//
// The folder (`--secure DIR`):
//   DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/governance.p7s   shared by every role
//   DIR/IDENTITY/cert.pem, key.pem, permissions.p7s                    one role's identity
// No Fast DDS header here: the roles' option structs include it.

#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::bus {

struct SecurityOptions {
  std::string dir;       // empty: an unsecured participant (no DDS-Security)
  std::string identity;  // the subfolder of dir with this participant's identity (e.g. "actor")
  bool enabled() const { return !dir.empty(); }
  bool operator==(const SecurityOptions&) const = default;
};

// The Fast DDS participant properties (name, value) of a checked security folder, or the
// first thing wrong with it ("DIR/actor/cert.pem: not signed by DIR/identity_ca.pem ...").
Result<std::vector<std::pair<std::string, std::string>>> security_properties(
    const SecurityOptions& options);

}  // namespace dancerl::bus
