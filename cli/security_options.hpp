#pragma once
// `--secure DIR [--identity NAME]` on every role: DDS-Security with the material of
// deploy/security/make-certs.sh (idl/bus/security.hpp). Without --secure a role joins
// unsecured, as before; a secured and an unsecured participant never see each other.

#include <CLI/CLI.hpp>
#include <string>

#include "idl/bus/security.hpp"

namespace dancerl::cli {

// `identity` is the role's default identity in the folder ("actor", "learner", ...).
inline void add_security_options(CLI::App* command, bus::SecurityOptions& security,
                                 const std::string& identity) {
  security.identity = identity;
  command->add_option(
      "--secure", security.dir,
      "DDS-Security: authenticate, access-control and encrypt with the folder made by "
      "deploy/security/make-certs.sh");
  command
      ->add_option("--identity", security.identity,
                   "Identity (subfolder) of the --secure folder to use")
      ->capture_default_str();
}

}  // namespace dancerl::cli
