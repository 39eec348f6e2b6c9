#include "proxbase/comms/openssl_handles.hpp"

#include <openssl/asn1.h>
#include <openssl/err.h>
#include <openssl/pem.h>

namespace proxbase::comms::ossl {

std::string mem_text(BIO* bio) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(bio, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string last_error() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return "";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  return text;
}

namespace {

Bio open_file(const std::string& path, std::string* error) {
  Bio bio(BIO_new_file(path.c_str(), "r"));
  if (!bio) {
    ERR_clear_error();
    *error = "cannot read";
  }
  return bio;
}

// One PEM object of a file, read by `read` (PEM_read_bio_X509, ...); `what` names it in the error.
template <class Handle, class Reader>
Handle read_pem(const std::string& path, std::string* error, Reader read, const char* what) {
  Bio bio = open_file(path, error);
  if (!bio) return nullptr;
  Handle h(read(bio.get(), nullptr, nullptr, nullptr));
  if (!h) *error = std::string("not ") + what + " (" + last_error() + ")";
  return h;
}

}  // namespace

Cert read_certificate(const std::string& path, std::string* error) {
  return read_pem<Cert>(path, error, PEM_read_bio_X509, "a PEM certificate");
}

Key read_private_key(const std::string& path, std::string* error) {
  return read_pem<Key>(path, error, PEM_read_bio_PrivateKey, "an unencrypted PEM private key");
}

Crl read_crl(const std::string& path, std::string* error) {
  return read_pem<Crl>(path, error, PEM_read_bio_X509_CRL, "a PEM certificate revocation list");
}

std::string subject_text(const X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  return mem_text(out.get());
}

std::time_t to_time_t(const ASN1_TIME* t) {
  struct tm tm {};
  if (ASN1_TIME_to_tm(t, &tm) != 1) return 0;
  return timegm(&tm);
}

std::string time_text(const ASN1_TIME* t) {
  const std::time_t seconds = to_time_t(t);
  struct tm tm {};
  gmtime_r(&seconds, &tm);
  char text[40];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return text;
}

std::optional<std::string> read_signed_document(const std::string& path, X509* signer_ca,
                                                std::string* error) {
  Bio bio = open_file(path, error);
  if (!bio) return std::nullopt;
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(bio.get(), &content_raw));
  Bio content(content_raw);
  if (!p7) {
    *error = "not an S/MIME signed document (" + last_error() + ")";
    return std::nullopt;
  }
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), signer_ca);
  Bio out(BIO_new(BIO_s_mem()));
  // PKCS7_TEXT: the signed content carries a text/plain MIME header (smime -sign -text), which
  // Cyclone expects too; verification strips it.
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1) {
    *error = "signature does not verify against the permissions CA (" + last_error() + ")";
    return std::nullopt;
  }
  return mem_text(out.get());
}

}  // namespace proxbase::comms::ossl
