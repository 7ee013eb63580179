#include "avf/dds/security.hpp"

#include <openssl/bio.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>

namespace avf::dds {

namespace fs = std::filesystem;

SecurityFiles security_files(const SecurityOptions& o) {
  const fs::path id = o.dir / o.identity;
  return {.identity_ca = o.dir / "identity_ca.pem",
          .permissions_ca = o.dir / "permissions_ca.pem",
          .governance = o.dir / "governance.p7s",
          .certificate = id / "cert.pem",
          .private_key = id / "key.pem",
          .permissions = id / "permissions.p7s"};
}

namespace {

// "" when `file` is a readable, non-empty regular file; else what is wrong, for `what`.
std::string check_file(const fs::path& file, const char* what) {
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (ec || !fs::exists(status)) return std::string(what) + " " + file.string() + " does not exist";
  if (!fs::is_regular_file(status)) return std::string(what) + " " + file.string() + " is not a file";
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::string(what) + " " + file.string() + " cannot be read";
  if (in.peek() == std::ifstream::traits_type::eof()) return std::string(what) + " " + file.string() + " is empty";
  return "";
}

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using X509Ptr = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;

X509Ptr read_certificate(const fs::path& file) {
  std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>> bio(BIO_new_file(file.c_str(), "r"));
  if (!bio) return nullptr;
  return X509Ptr(PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
}

std::string time_text(const ASN1_TIME* t) {
  std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>> bio(BIO_new(BIO_s_mem()));
  if (!bio || ASN1_TIME_print(bio.get(), t) != 1) return "?";
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

// Fast DDS refuses an expired certificate, or one of another CA, without saying which
// (an empty error): the same checks here, with the reason and the remedy.
std::string check_certificate(const fs::path& cert_file, const fs::path& ca_file, const SecurityOptions& o) {
  const X509Ptr cert = read_certificate(cert_file);
  if (!cert) return "the certificate " + cert_file.string() + " is not a PEM certificate";
  const X509Ptr ca = read_certificate(ca_file);
  if (!ca) return "the identity CA " + ca_file.string() + " is not a PEM certificate";
  const std::string rotate = " (deploy/security/make-lab-pki.sh " + o.dir.string() + " --rotate " + o.identity + ")";
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0)
    return "the certificate " + cert_file.string() + " expired on " + time_text(X509_get0_notAfter(cert.get())) + rotate;
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0)
    return "the certificate " + cert_file.string() + " is valid only from " +
           time_text(X509_get0_notBefore(cert.get())) + " (is this machine's clock right?)";
  StorePtr store(X509_STORE_new());
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (!store || !ctx || X509_STORE_add_cert(store.get(), ca.get()) != 1 ||
      X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr) != 1)
    return "cannot check the certificate " + cert_file.string() + " (OpenSSL)";
  if (X509_verify_cert(ctx.get()) != 1)
    return "the certificate " + cert_file.string() + " is not one of the identity CA " + ca_file.string() + ": " +
           X509_verify_cert_error_string(X509_STORE_CTX_get_error(ctx.get()));
  return "";
}

}  // namespace

std::vector<std::string> check_security(const SecurityOptions& o) {
  std::vector<std::string> problems;
  if (!o.enabled) return problems;
  if (o.dir.empty()) {
    problems.push_back("security is on but no security directory is named (deploy/security/make-lab-pki.sh writes one)");
    return problems;
  }
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec)) {
    problems.push_back("security directory " + o.dir.string() +
                       " does not exist (create it with deploy/security/make-lab-pki.sh DIR)");
    return problems;
  }
  if (o.identity.empty() || o.identity.find('/') != std::string::npos || o.identity == "." || o.identity == "..") {
    problems.push_back("identity '" + o.identity + "' is not a name of a sub-directory of " + o.dir.string());
    return problems;
  }
  const SecurityFiles f = security_files(o);
  for (const auto& [file, what] : {std::pair{f.identity_ca, "the identity CA"},
                                   std::pair{f.permissions_ca, "the permissions CA"},
                                   std::pair{f.governance, "the signed governance"}}) {
    if (std::string why = check_file(file, what); !why.empty()) problems.push_back(why);
  }
  if (!fs::is_directory(o.dir / o.identity, ec)) {
    problems.push_back("no identity '" + o.identity + "' in " + o.dir.string() +
                       " (make it with deploy/security/make-lab-pki.sh " + o.dir.string() + " --identity " +
                       o.identity + ")");
    return problems;
  }
  for (const auto& [file, what] : {std::pair{f.certificate, "the certificate"},
                                   std::pair{f.private_key, "the private key"},
                                   std::pair{f.permissions, "the signed permissions"}}) {
    if (std::string why = check_file(file, what); !why.empty()) problems.push_back(why);
  }
  if (problems.empty()) {
    if (std::string why = check_certificate(f.certificate, f.identity_ca, o); !why.empty()) problems.push_back(why);
  }
  // A key others can read is a key others can use to be this process.
  struct stat st {};
  if (::stat(f.private_key.c_str(), &st) == 0 && (st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    problems.push_back("the private key " + f.private_key.string() + " is open to other users (mode " + mode +
                       "): chmod 600 it");
  }
  return problems;
}

std::vector<std::pair<std::string, std::string>> security_properties(const SecurityOptions& o) {
  const SecurityFiles f = security_files(o);
  const auto uri = [](const fs::path& p) { return "file://" + fs::absolute(p).string(); };
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(f.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace avf::dds
