#include "idl/bus/security.hpp"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

#include <cctype>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>

namespace dancerl::bus {
namespace {

namespace fs = std::filesystem;

template <auto Free>
struct Freer {
  template <class T>
  void operator()(T* p) const {
    Free(p);
  }
};
using X509Ptr = std::unique_ptr<X509, Freer<X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Freer<EVP_PKEY_free>>;
using BioPtr = std::unique_ptr<BIO, Freer<BIO_free_all>>;
using StorePtr = std::unique_ptr<X509_STORE, Freer<X509_STORE_free>>;
using StoreCtxPtr = std::unique_ptr<X509_STORE_CTX, Freer<X509_STORE_CTX_free>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Freer<PKCS7_free>>;

// The reason of the newest OpenSSL error (and the queue emptied), for messages.
std::string openssl_reason() {
  const unsigned long code = ERR_peek_last_error();
  ERR_clear_error();
  if (code == 0) return "";
  const char* reason = ERR_reason_error_string(code);
  return reason != nullptr ? std::string(" (openssl: ") + reason + ")" : "";
}

Result<BioPtr> open_file(const std::string& path) {
  BioPtr bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) return fail_file(path, "cannot be read" + openssl_reason());
  return bio;
}

Result<X509Ptr> load_certificate(const std::string& path) {
  auto bio = open_file(path);
  if (!bio) return std::unexpected(bio.error());
  X509Ptr cert(PEM_read_bio_X509(bio->get(), nullptr, nullptr, nullptr));
  if (!cert) return fail_file(path, "not a PEM certificate" + openssl_reason());
  return cert;
}

// A password prompt would hang a service: encrypted keys are refused instead.
int no_password(char*, int, int, void*) {
  return 0;
}

Result<KeyPtr> load_private_key(const std::string& path) {
  auto bio = open_file(path);
  if (!bio) return std::unexpected(bio.error());
  KeyPtr key(PEM_read_bio_PrivateKey(bio->get(), nullptr, no_password, nullptr));
  if (!key) return fail_file(path, "not an unencrypted PEM private key" + openssl_reason());
  return key;
}

Result<StorePtr> store_of(X509* ca) {
  StorePtr store(X509_STORE_new());
  if (!store || X509_STORE_add_cert(store.get(), ca) != 1)
    return fail("openssl: cannot make a certificate store");
  return store;
}

// Checks `cert` chains to `ca` and that both are valid now.
Status verify_certificate(X509* cert, const std::string& cert_path, X509* ca,
                          const std::string& ca_path) {
  auto store = store_of(ca);
  if (!store) return std::unexpected(store.error());
  StoreCtxPtr ctx(X509_STORE_CTX_new());
  if (!ctx || X509_STORE_CTX_init(ctx.get(), store->get(), cert, nullptr) != 1)
    return fail("openssl: cannot make a verification context");
  if (X509_verify_cert(ctx.get()) == 1) return {};
  const int code = X509_STORE_CTX_get_error(ctx.get());
  ERR_clear_error();
  std::string why = X509_verify_cert_error_string(code);
  if (code == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT_LOCALLY ||
      code == X509_V_ERR_CERT_SIGNATURE_FAILURE || code == X509_V_ERR_UNABLE_TO_GET_ISSUER_CERT)
    return fail_file(cert_path,
                     "not signed by " + ca_path + " (" + why + ": a certificate of another CA?)");
  return fail_file(cert_path, "rejected against " + ca_path + ": " + why);
}

// The text of an S/MIME document signed by the permissions CA.
Result<std::string> verified_document(const std::string& path, X509* ca,
                                      const std::string& ca_path) {
  auto bio = open_file(path);
  if (!bio) return std::unexpected(bio.error());
  BIO* content = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(bio->get(), &content));
  BioPtr content_owner(content);
  if (!p7) return fail_file(path, "not an S/MIME signed document" + openssl_reason());
  auto store = store_of(ca);
  if (!store) return std::unexpected(store.error());
  BioPtr out(BIO_new(BIO_s_mem()));
  // What Fast DDS's Access-Permissions plugin does with it.
  if (PKCS7_verify(p7.get(), nullptr, store->get(), content, out.get(), PKCS7_TEXT) != 1)
    return fail_file(path, "its signature does not verify against " + ca_path + openssl_reason());
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<size_t>(size));
}

// The certificate's subject as Fast DDS's PKI-DH prints it (RFC 2253: "CN=...,O=...").
std::string subject_of(X509* cert) {
  BioPtr out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0,
                     XN_FLAG_RFC2253 & ~ASN1_STRFLGS_ESC_MSB);
  char* data = nullptr;
  const long size = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<size_t>(size));
}

// "CN=a b, O=c" and "CN=a b,O=c" name the same subject.
std::string normalized_subject(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    const bool space = std::isspace(static_cast<unsigned char>(s[i])) != 0;
    if (space && (out.empty() || out.back() == ',' || out.back() == '=')) continue;
    if ((s[i] == ',' || s[i] == '=') && !out.empty() && out.back() == ' ') out.pop_back();
    out.push_back(s[i]);
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

// The text of <tag>...</tag> in [from, to) of `xml`, or "".
std::string element(const std::string& xml, const std::string& tag, size_t from, size_t to) {
  const size_t at = xml.find("<" + tag + ">", from);
  if (at == std::string::npos || at >= to) return "";
  const size_t begin = at + tag.size() + 2;
  const size_t end = xml.find("</" + tag + ">", begin);
  return end == std::string::npos || end > to ? "" : xml.substr(begin, end - begin);
}

// The grant of `subject` (from its <subject_name> to its </grant>), or nothing.
std::optional<std::pair<size_t, size_t>> grant_of(const std::string& permissions,
                                                  const std::string& subject) {
  const std::string open = "<subject_name>";
  for (size_t at = permissions.find(open); at != std::string::npos;
       at = permissions.find(open, at + 1)) {
    size_t end = permissions.find("</grant>", at);
    if (end == std::string::npos) end = permissions.size();
    if (normalized_subject(element(permissions, "subject_name", at, end)) ==
        normalized_subject(subject))
      return std::pair{at, end};
  }
  return std::nullopt;
}

// Now in the permissions' xs:dateTime form (UTC), which compares as text.
std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

}  // namespace

Result<std::vector<std::pair<std::string, std::string>>> security_properties(
    const SecurityOptions& o) {
  const std::string make = "deploy/security/make-certs.sh --out " + o.dir;
  std::error_code ec;
  if (!fs::is_directory(o.dir, ec))
    return fail_file(o.dir, "no such folder of DDS-Security material (make one with " + make + ")");
  if (o.identity.empty()) return fail_file(o.dir, "no identity given (--identity NAME)");
  const fs::path dir = fs::absolute(o.dir, ec);
  const fs::path identity = dir / o.identity;
  if (!fs::is_directory(identity, ec))
    return fail_file((fs::path(o.dir) / o.identity).string(), "no identity '" + o.identity +
                                                                  "' here (make it with " + make +
                                                                  " --roles " + o.identity + ")");
  const std::string identity_ca = (dir / "identity_ca.pem").string();
  const std::string permissions_ca = (dir / "permissions_ca.pem").string();
  const std::string governance = (dir / "governance.p7s").string();
  const std::string certificate = (identity / "cert.pem").string();
  const std::string private_key = (identity / "key.pem").string();
  const std::string permissions = (identity / "permissions.p7s").string();
  for (const std::string& path :
       {identity_ca, permissions_ca, governance, certificate, private_key, permissions})
    if (!fs::is_regular_file(path, ec)) return fail_file(path, "missing (made by " + make + ")");

  auto id_ca = load_certificate(identity_ca);
  if (!id_ca) return std::unexpected(id_ca.error());
  auto perm_ca = load_certificate(permissions_ca);
  if (!perm_ca) return std::unexpected(perm_ca.error());
  auto cert = load_certificate(certificate);
  if (!cert) return std::unexpected(cert.error());
  if (auto v = verify_certificate(cert->get(), certificate, id_ca->get(), identity_ca); !v)
    return std::unexpected(v.error());
  auto key = load_private_key(private_key);
  if (!key) return std::unexpected(key.error());
  if (X509_check_private_key(cert->get(), key->get()) != 1) {
    ERR_clear_error();
    return fail_file(private_key, "is not the private key of " + certificate);
  }
  if (auto g = verified_document(governance, perm_ca->get(), permissions_ca); !g)
    return std::unexpected(g.error());
  auto grants = verified_document(permissions, perm_ca->get(), permissions_ca);
  if (!grants) return std::unexpected(grants.error());
  const std::string subject = subject_of(cert->get());
  const auto grant = grant_of(*grants, subject);
  if (!grant)
    return fail_file(permissions,
                     "grants nothing to '" + subject + "', the subject of " + certificate);
  const std::string now = utc_now();
  const std::string not_before =
      element(*grants, "not_before", grant->first, grant->second).substr(0, 19);
  const std::string not_after =
      element(*grants, "not_after", grant->first, grant->second).substr(0, 19);
  if (!not_before.empty() && now < not_before)
    return fail_file(permissions,
                     "the grant of '" + subject + "' is valid only from " + not_before + " (UTC)");
  if (!not_after.empty() && now > not_after)
    return fail_file(permissions,
                     "the grant of '" + subject + "' expired at " + not_after + " (UTC)");

  const auto uri = [](const std::string& path) { return "file://" + path; };
  return std::vector<std::pair<std::string, std::string>>{
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace dancerl::bus
