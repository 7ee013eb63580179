// DDS Security for a participant (OMG DDS Security 1.1 through Fast DDS 2.9's builtin
// plugins: PKI-DH authentication, Access-Permissions, AES-GCM-GMAC).
//
// A lab's security directory (written by deploy/security/make-lab-pki.sh) holds the CA
// and the signed governance for everyone, and one sub-directory per identity with its
// certificate, private key and signed permissions:
//
//   DIR/identity_ca.pem  DIR/permissions_ca.pem  DIR/governance.p7s
//   DIR/IDENTITY/cert.pem  DIR/IDENTITY/key.pem  DIR/IDENTITY/permissions.p7s
//
// docs/security.md says who may do what, and why.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace avf::dds {

struct SecurityOptions {
  bool enabled = false;
  std::filesystem::path dir;  // the lab's security directory
  std::string identity;       // the sub-directory: whose certificate, key and permissions
};

// The files a secured participant loads, from the options (no check that they exist).
struct SecurityFiles {
  std::filesystem::path identity_ca, permissions_ca, governance, certificate, private_key, permissions;
};
SecurityFiles security_files(const SecurityOptions& options);

// What is missing or unusable before a secured participant is created: each entry names
// the file (or the directory, or the identity) and what is wrong with it, and the remedy
// where there is one. Empty: all there, or security is off. Checks the certificate's
// dates and that the identity CA signed it (Fast DDS refuses both without a reason); the
// signatures of the governance and the permissions are Fast DDS's to judge (the
// participant's creation then fails with its reasons).
std::vector<std::string> check_security(const SecurityOptions& options);

// The participant properties that switch the three builtin plugins on with those files
// (name, value), in Fast DDS's property names.
std::vector<std::pair<std::string, std::string>> security_properties(const SecurityOptions& options);

}  // namespace avf::dds
