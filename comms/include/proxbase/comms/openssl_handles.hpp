// Owning handles for the OpenSSL objects the security code uses, and the few reads every user of
// them needs (a PEM certificate or key from a file, a verified S/MIME document). Not for the RT
// thread.
#pragma once

#include <openssl/bio.h>
#include <openssl/evp.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>

#include <ctime>
#include <memory>
#include <optional>
#include <string>

namespace proxbase::comms::ossl {

struct Free {
  void operator()(BIO* p) const noexcept { BIO_free_all(p); }
  void operator()(X509* p) const noexcept { X509_free(p); }
  void operator()(EVP_PKEY* p) const noexcept { EVP_PKEY_free(p); }
  void operator()(PKCS7* p) const noexcept { PKCS7_free(p); }
  void operator()(X509_STORE* p) const noexcept { X509_STORE_free(p); }
  void operator()(X509_STORE_CTX* p) const noexcept { X509_STORE_CTX_free(p); }
  void operator()(X509_CRL* p) const noexcept { X509_CRL_free(p); }
};
using Bio = std::unique_ptr<BIO, Free>;
using Cert = std::unique_ptr<X509, Free>;
using Key = std::unique_ptr<EVP_PKEY, Free>;
using Pkcs7 = std::unique_ptr<PKCS7, Free>;
using Store = std::unique_ptr<X509_STORE, Free>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Free>;
using Crl = std::unique_ptr<X509_CRL, Free>;

// What a memory BIO holds, as a string.
std::string mem_text(BIO* bio);

// The oldest queued OpenSSL error as text ("" when none); clears the queue.
std::string last_error();

// nullptr with *error set ("cannot read", "not a PEM certificate: ...") on failure.
Cert read_certificate(const std::string& path, std::string* error);
Key read_private_key(const std::string& path, std::string* error);
Crl read_crl(const std::string& path, std::string* error);

// Subject as RFC 2253 text ("CN=daemon,O=proxbase"), the form permissions documents use.
std::string subject_text(const X509* cert);
// "2027-12-16 18:49:47 UTC"
std::string time_text(const ASN1_TIME* t);
std::time_t to_time_t(const ASN1_TIME* t);

// The content of an S/MIME signed document (as `openssl smime -sign -text` writes it and Cyclone
// reads it) if its signature verifies against `signer_ca`; std::nullopt with *error otherwise.
std::optional<std::string> read_signed_document(const std::string& path, X509* signer_ca,
                                                std::string* error);

}  // namespace proxbase::comms::ossl
