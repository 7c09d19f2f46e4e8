// TLS on a gRPC link, one way for every daemon and client (docs/security.md). With TLS the
// link is mutual by default: each end proves itself with a certificate signed by the CA the
// other end trusts, and a server reads its caller's identity from the verified certificate.
// Without TLS a link is plaintext, which is allowed only on loopback.
#pragma once

#include <grpcpp/grpcpp.h>

#include <cctype>
#include <memory>
#include <string>
#include <vector>

#include "vgm/common/status.h"
#include "vgm/io/json_fields.h"

namespace vgm {

struct TlsOptions {
  std::string cert;  // PEM file: this end's certificate (chain)
  std::string key;   // PEM file: its private key
  std::string ca;    // PEM file: the CA certificate(s) the other end's certificate must chain to
  // Server only: refuse callers without a certificate from `ca` (mutual TLS). false: any
  // caller may connect and authenticates with a bearer token over the encrypted link.
  bool require_client_cert = true;
  // Server only. The common names of the client certificates allowed to call (empty: any
  // certificate `ca` signed): a CA that signs more than this server's callers is pinned down.
  std::vector<std::string> allowed_clients;
  // Server only. SHA-256 fingerprints of client certificates refused although `ca` signed them
  // (a lost laptop's), as `openssl x509 -noout -fingerprint -sha256` prints them (hex, with or
  // without colons, any case).
  std::vector<std::string> revoked_sha256;
  bool enabled() const { return !cert.empty() || !key.empty() || !ca.empty(); }
};

// A configuration's TLS object {"cert", "key", "ca"[, "require_client_cert"]} (the last for a
// server only); absent: TLS off. Relative paths are the caller's to resolve.
inline Status ReadTlsOptions(JsonFields& parent, const std::string& key, bool server,
                             TlsOptions* out) {
  JsonFields tls(parent.Child(key), parent.Name(key));
  VGM_RETURN_IF_ERROR(tls.String("cert", &out->cert));
  VGM_RETURN_IF_ERROR(tls.String("key", &out->key));
  VGM_RETURN_IF_ERROR(tls.String("ca", &out->ca));
  if (server) {
    VGM_RETURN_IF_ERROR(tls.Bool("require_client_cert", &out->require_client_cert));
    VGM_RETURN_IF_ERROR(tls.Strings("allowed_clients", &out->allowed_clients));
    VGM_RETURN_IF_ERROR(tls.Strings("revoked_sha256", &out->revoked_sha256));
    for (std::string& fingerprint : out->revoked_sha256) {
      std::string hex;
      for (const char c : fingerprint) {
        if (c == ':') continue;
        if (!std::isxdigit(static_cast<unsigned char>(c))) {
          return InvalidInput(tls.Name("revoked_sha256") + ": '" + fingerprint +
                              "' is not a hexadecimal fingerprint");
        }
        hex += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      }
      if (hex.size() != 64) {
        return InvalidInput(tls.Name("revoked_sha256") + ": '" + fingerprint +
                            "' is not 32 bytes (SHA-256)");
      }
      fingerprint = hex;
    }
  }
  return tls.Check();
}

// Whether "host:port" names this machine's loopback (127.0.0.0/8, ::1, localhost).
bool IsLoopback(const std::string& address);

// The credentials a server listening on `listen` uses: TLS from `tls`, or plaintext when no
// TLS is configured and `listen` is a loopback address. kInvalidInput naming `field` (the
// configuration's TLS field) and the file or the rule broken.
StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const TlsOptions& tls,
                                                                         const std::string& listen,
                                                                         const std::string& field);

// The credentials a client dialling `target` uses: TLS trusting `tls.ca` and presenting
// `tls.cert` (when given), or plaintext when none is configured and `target` is loopback.
StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const TlsOptions& tls, const std::string& target, const std::string& field);

// The common name of the caller's verified certificate; empty without one (plaintext, or TLS
// without a client certificate).
std::string PeerCertificateName(const grpc::ServerContext& context);

}  // namespace vgm
