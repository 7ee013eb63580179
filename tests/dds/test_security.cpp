// check_security and security_properties (common/dds/security.hpp): what a secured
// participant refuses to start with, and what it hands Fast DDS. The certificates are
// made here with OpenSSL: one CA, and certificates valid now, expired, not yet valid, and
// signed by another CA.
#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "avf/dds/participant.hpp"
#include "avf/dds/security.hpp"

namespace avf::dds {
namespace {

namespace fs = std::filesystem;

struct Key {
  EVP_PKEY* key = EVP_EC_gen("prime256v1");
  ~Key() { EVP_PKEY_free(key); }
};

// A certificate for `cn`, valid from now + from_s to now + to_s, signed by `issuer_key`
// under `issuer` (itself when null).
X509* make_cert(const std::string& cn, EVP_PKEY* key, long from_s, long to_s, X509* issuer, EVP_PKEY* issuer_key) {
  X509* c = X509_new();
  X509_set_version(c, 2);
  ASN1_INTEGER_set(X509_get_serialNumber(c), static_cast<long>(std::hash<std::string>{}(cn) & 0x7fffffff));
  X509_gmtime_adj(X509_getm_notBefore(c), from_s);
  X509_gmtime_adj(X509_getm_notAfter(c), to_s);
  X509_NAME* name = X509_get_subject_name(c);
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, reinterpret_cast<const unsigned char*>("AVF Lab"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(cn.c_str()), -1, -1, 0);
  X509_set_issuer_name(c, issuer ? X509_get_subject_name(issuer) : name);
  X509_set_pubkey(c, key);
  if (!issuer) {  // a CA: OpenSSL accepts no issuer without the CA flag
    X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, nullptr, NID_basic_constraints, "critical,CA:TRUE");
    X509_add_ext(c, ext, -1);
    X509_EXTENSION_free(ext);
  }
  X509_sign(c, issuer_key, EVP_sha256());
  return c;
}

void write_pem(const fs::path& file, X509* c) {
  FILE* f = std::fopen(file.c_str(), "w");
  ASSERT_NE(f, nullptr);
  PEM_write_X509(f, c);
  std::fclose(f);
}

void write_text(const fs::path& file, const std::string& text, mode_t mode = 0644) {
  std::ofstream(file) << text;
  ::chmod(file.c_str(), mode);
}

class SecurityCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("avf_security_test_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir / "robot-driver");
    ca = make_cert("AVF Lab CA", ca_key.key, -3600, 86400, nullptr, ca_key.key);
    write_pem(dir / "identity_ca.pem", ca);
    write_pem(dir / "permissions_ca.pem", ca);
    write_text(dir / "governance.p7s", "signed governance");
    use_cert(-60, 3600, ca, ca_key.key);
    write_text(dir / "robot-driver" / "key.pem", "the key", 0600);
    write_text(dir / "robot-driver" / "permissions.p7s", "signed permissions");
  }
  void TearDown() override {
    X509_free(ca);
    fs::remove_all(dir);
  }
  void use_cert(long from_s, long to_s, X509* issuer, EVP_PKEY* issuer_key) {
    X509* c = make_cert("robot-driver", id_key.key, from_s, to_s, issuer, issuer_key);
    write_pem(dir / "robot-driver" / "cert.pem", c);
    X509_free(c);
  }
  SecurityOptions options() const { return {.enabled = true, .dir = dir, .identity = "robot-driver"}; }
  static bool any_contains(const std::vector<std::string>& v, const std::string& text) {
    return std::any_of(v.begin(), v.end(), [&](const std::string& s) { return s.find(text) != std::string::npos; });
  }

  fs::path dir;
  Key ca_key, id_key;
  X509* ca = nullptr;
};

TEST_F(SecurityCheck, AValidIdentityPasses) {
  const auto p = check_security(options());
  EXPECT_TRUE(p.empty()) << p[0];
}

TEST_F(SecurityCheck, OffChecksNothing) {
  SecurityOptions o = options();
  o.enabled = false;
  o.dir = dir / "nowhere";
  EXPECT_TRUE(check_security(o).empty());
}

TEST_F(SecurityCheck, AMissingDirectoryOrIdentityIsNamed) {
  SecurityOptions o = options();
  o.dir = dir / "nowhere";
  auto p = check_security(o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find((dir / "nowhere").string() + " does not exist"), std::string::npos) << p[0];
  o = options();
  o.identity = "fixture-controller";
  p = check_security(o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("no identity 'fixture-controller'"), std::string::npos) << p[0];
  EXPECT_NE(p[0].find("--identity fixture-controller"), std::string::npos) << p[0];
  o.identity = "../robot-driver";
  EXPECT_TRUE(any_contains(check_security(o), "is not a name of a sub-directory"));
  o.identity = "";
  EXPECT_TRUE(any_contains(check_security(o), "is not a name of a sub-directory"));
}

TEST_F(SecurityCheck, EveryMissingOrEmptyFileIsNamed) {
  fs::remove(dir / "governance.p7s");
  fs::remove(dir / "robot-driver" / "key.pem");
  write_text(dir / "robot-driver" / "permissions.p7s", "");
  const auto p = check_security(options());
  EXPECT_TRUE(any_contains(p, "signed governance " + (dir / "governance.p7s").string() + " does not exist"));
  EXPECT_TRUE(any_contains(p, "private key " + (dir / "robot-driver" / "key.pem").string() + " does not exist"));
  EXPECT_TRUE(any_contains(p, "permissions " + (dir / "robot-driver" / "permissions.p7s").string() + " is empty"));
  EXPECT_EQ(p.size(), 3u);
}

TEST_F(SecurityCheck, AKeyOthersCanReadIsRefused) {
  ::chmod((dir / "robot-driver" / "key.pem").c_str(), 0640);
  const auto p = check_security(options());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("open to other users (mode 0640)"), std::string::npos) << p[0];
}

TEST_F(SecurityCheck, AnExpiredCertificateIsRefusedWithItsDateAndTheRemedy) {
  use_cert(-7200, -3600, ca, ca_key.key);
  const auto p = check_security(options());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("cert.pem expired on"), std::string::npos) << p[0];
  EXPECT_NE(p[0].find("--rotate robot-driver"), std::string::npos) << p[0];
}

TEST_F(SecurityCheck, ACertificateNotYetValidIsRefused) {
  use_cert(3600, 7200, ca, ca_key.key);
  const auto p = check_security(options());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("is valid only from"), std::string::npos) << p[0];
}

TEST_F(SecurityCheck, ACertificateOfAnotherCaIsRefused) {
  Key other_key;
  X509* other = make_cert("Other Lab CA", other_key.key, -3600, 86400, nullptr, other_key.key);
  use_cert(-60, 3600, other, other_key.key);
  X509_free(other);
  const auto p = check_security(options());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("is not one of the identity CA"), std::string::npos) << p[0];
}

TEST_F(SecurityCheck, ANonPemCertificateIsRefused) {
  write_text(dir / "robot-driver" / "cert.pem", "not a certificate");
  const auto p = check_security(options());
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("is not a PEM certificate"), std::string::npos) << p[0];
}

TEST_F(SecurityCheck, PropertiesNameTheThreePluginsAndAbsoluteFileUris) {
  SecurityOptions o = options();
  const auto props = security_properties(o);
  auto value = [&](const std::string& name) {
    for (const auto& [n, v] : props)
      if (n == name) return v;
    return std::string();
  };
  EXPECT_EQ(value("dds.sec.auth.plugin"), "builtin.PKI-DH");
  EXPECT_EQ(value("dds.sec.access.plugin"), "builtin.Access-Permissions");
  EXPECT_EQ(value("dds.sec.crypto.plugin"), "builtin.AES-GCM-GMAC");
  EXPECT_EQ(value("dds.sec.auth.builtin.PKI-DH.identity_certificate"),
            "file://" + (dir / "robot-driver" / "cert.pem").string());
  EXPECT_EQ(value("dds.sec.access.builtin.Access-Permissions.governance"), "file://" + (dir / "governance.p7s").string());
  EXPECT_EQ(props.size(), 9u);
}

}  // namespace
}  // namespace avf::dds

namespace avf::dds {
namespace {

// The discovery options where multicast does not reach (docs/running.md, Several hosts).
TEST(DiscoveryOptions, PeersMustBeIpv4AddressesAndAServerExcludesSecurityAndPeers) {
  ParticipantOptions o;
  EXPECT_TRUE(check_discovery(o).empty());
  o.peers = {"169.254.77.1", "10.0.0.2"};
  EXPECT_TRUE(check_discovery(o).empty());
  o.peers = {"169.254.77.1", "robot-pc", ""};
  auto p = check_discovery(o);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_NE(p[0].find("peer 'robot-pc' is not an IPv4 address"), std::string::npos) << p[0];
  EXPECT_NE(p[1].find("peer '' is not an IPv4 address"), std::string::npos) << p[1];
  o.peers.clear();
  o.discovery_server = "169.254.77.3:11811";
  EXPECT_TRUE(check_discovery(o).empty());
  o.discovery_server = "169.254.77.3:11811;169.254.77.4:11812";
  EXPECT_TRUE(check_discovery(o).empty());
  o.discovery_server = "not a server";
  p = check_discovery(o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("is not a list of IP:PORT"), std::string::npos) << p[0];
  o.discovery_server = "169.254.77.3:11811";
  o.security.enabled = true;
  p = check_discovery(o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("cannot be used with DDS Security"), std::string::npos) << p[0];
  o.security.enabled = false;
  o.peers = {"169.254.77.1"};
  p = check_discovery(o);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("not both"), std::string::npos) << p[0];
}


TEST(DiscoveryOptions, ThePeersListIsSplitAtCommasAndTrimmed) {
  EXPECT_TRUE(parse_peers("").empty());
  EXPECT_EQ(parse_peers("169.254.77.1"), (std::vector<std::string>{"169.254.77.1"}));
  EXPECT_EQ(parse_peers(" 169.254.77.1 ,169.254.77.2"), (std::vector<std::string>{"169.254.77.1", "169.254.77.2"}));
  // An empty item stays, so that check_discovery names it.
  EXPECT_EQ(parse_peers("10.0.0.1,,10.0.0.2,"), (std::vector<std::string>{"10.0.0.1", "", "10.0.0.2", ""}));
}

}  // namespace
}  // namespace avf::dds
