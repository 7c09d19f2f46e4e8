#include "vgm/rpc/tls.h"

#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>

#include <grpcpp/security/auth_metadata_processor.h>

#include <set>

#include "vgm/io/text.h"
#include "vgm/plan/plan_signing.h"

namespace vgm {
namespace {

StatusOr<std::string> ReadPem(const std::string& path, const std::string& field) {
  std::optional<std::string> text = ReadFile(path);
  if (!text) return InvalidInput(field + ": cannot read '" + path + "'");
  if (text->find("-----BEGIN ") == std::string::npos) {
    return InvalidInput(field + ": '" + path + "' is not a PEM file (no -----BEGIN line)");
  }
  return *std::move(text);
}

std::string HostOf(const std::string& address) {
  std::string host = address;
  if (const size_t scheme = host.find("://"); scheme != std::string::npos) {
    host = host.substr(scheme + 3);
  } else if (host.rfind("ipv4:", 0) == 0 || host.rfind("ipv6:", 0) == 0 ||
             host.rfind("dns:", 0) == 0) {
    host = host.substr(host.find(':') + 1);
  }
  if (!host.empty() && host.front() == '[') return host.substr(1, host.find(']') - 1);
  const size_t colon = host.rfind(':');
  return colon == std::string::npos ? host : host.substr(0, colon);
}

// A PEM certificate's DER bytes (the base64 between its BEGIN and END lines).
std::string DerOf(const std::string& pem) {
  const size_t begin = pem.find("-----BEGIN");
  const size_t body = pem.find('\n', begin);
  const size_t end = pem.find("-----END", body);
  if (begin == std::string::npos || body == std::string::npos || end == std::string::npos)
    return "";
  std::string der;
  uint32_t bits = 0;
  int count = 0;
  for (size_t i = body; i < end; ++i) {
    const char c = pem[i];
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    if (c >= '0' && c <= '9') v = c - '0' + 52;
    if (c == '+') v = 62;
    if (c == '/') v = 63;
    if (v < 0) continue;  // line breaks, padding
    bits = (bits << 6) | static_cast<uint32_t>(v);
    count += 6;
    if (count >= 8) {
      count -= 8;
      der += static_cast<char>((bits >> count) & 0xFF);
    }
  }
  return der;
}

// Every call's caller checked against the server's pins and revocations (docs/security.md):
// one place for every RPC of the server, before any handler runs.
class PeerPolicy final : public grpc::AuthMetadataProcessor {
 public:
  PeerPolicy(const std::vector<std::string>& allowed, const std::vector<std::string>& revoked)
      : allowed_(allowed.begin(), allowed.end()), revoked_(revoked.begin(), revoked.end()) {}
  bool IsBlocking() const override { return false; }
  grpc::Status Process(const InputMetadata&, grpc::AuthContext* context, OutputMetadata*,
                       OutputMetadata*) override {
    std::string name;
    for (const grpc::string_ref& n : context->FindPropertyValues("x509_common_name"))
      name.assign(n.data(), n.size());
    for (const grpc::string_ref& pem : context->FindPropertyValues("x509_pem_cert")) {
      const std::string fingerprint = Sha256Hex(DerOf(std::string(pem.data(), pem.size())));
      if (revoked_.count(fingerprint)) {
        return {grpc::StatusCode::UNAUTHENTICATED,
                "the certificate of '" + name + "' (SHA-256 " + fingerprint + ") is revoked"};
      }
    }
    if (!allowed_.empty() && !allowed_.count(name)) {
      return {grpc::StatusCode::UNAUTHENTICATED,
              name.empty() ? std::string("a client certificate is needed")
                           : "the certificate of '" + name + "' is not among this server's "
                             "allowed_clients"};
    }
    return grpc::Status::OK;
  }

 private:
  std::set<std::string> allowed_, revoked_;
};

}  // namespace

bool IsLoopback(const std::string& address) {
  const std::string host = HostOf(address);
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(const TlsOptions& tls,
                                                                         const std::string& listen,
                                                                         const std::string& field) {
  if (!tls.enabled()) {
    if (!IsLoopback(listen)) {
      return InvalidInput(field + ": listening on " + listen +
                          " needs TLS (cert, key and ca): plaintext is only for loopback");
    }
    return grpc::InsecureServerCredentials();
  }
  if (tls.cert.empty() || tls.key.empty() || tls.ca.empty()) {
    return InvalidInput(field + ": cert, key and ca are all needed for TLS");
  }
  VGM_ASSIGN_OR_RETURN(std::string cert, ReadPem(tls.cert, field + ".cert"));
  VGM_ASSIGN_OR_RETURN(std::string key, ReadPem(tls.key, field + ".key"));
  VGM_ASSIGN_OR_RETURN(std::string ca, ReadPem(tls.ca, field + ".ca"));
  grpc::SslServerCredentialsOptions options(
      tls.require_client_cert ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
                              : GRPC_SSL_REQUEST_CLIENT_CERTIFICATE_AND_VERIFY);
  options.pem_root_certs = std::move(ca);
  options.pem_key_cert_pairs.push_back({std::move(key), std::move(cert)});
  std::shared_ptr<grpc::ServerCredentials> credentials = grpc::SslServerCredentials(options);
  if (!tls.allowed_clients.empty() || !tls.revoked_sha256.empty()) {
    credentials->SetAuthMetadataProcessor(
        std::make_shared<PeerPolicy>(tls.allowed_clients, tls.revoked_sha256));
  }
  return credentials;
}

StatusOr<std::shared_ptr<grpc::ChannelCredentials>> MakeChannelCredentials(
    const TlsOptions& tls, const std::string& target, const std::string& field) {
  if (!tls.enabled()) {
    if (!IsLoopback(target)) {
      return InvalidInput(field + ": " + target +
                          " is not loopback: give the CA (and this end's certificate and key) "
                          "for TLS; plaintext is only for loopback");
    }
    return grpc::InsecureChannelCredentials();
  }
  if (tls.ca.empty()) return InvalidInput(field + ": TLS needs the CA that signed the server");
  if (tls.cert.empty() != tls.key.empty()) {
    return InvalidInput(field + ": a certificate needs its key, and a key its certificate");
  }
  grpc::SslCredentialsOptions options;
  VGM_ASSIGN_OR_RETURN(options.pem_root_certs, ReadPem(tls.ca, field + ".ca"));
  if (!tls.cert.empty()) {
    VGM_ASSIGN_OR_RETURN(options.pem_cert_chain, ReadPem(tls.cert, field + ".cert"));
    VGM_ASSIGN_OR_RETURN(options.pem_private_key, ReadPem(tls.key, field + ".key"));
  }
  return grpc::SslCredentials(options);
}

std::string PeerCertificateName(const grpc::ServerContext& context) {
  const std::shared_ptr<const grpc::AuthContext> auth = context.auth_context();
  if (auth == nullptr || !auth->IsPeerAuthenticated()) return "";
  const std::vector<grpc::string_ref> names = auth->FindPropertyValues("x509_common_name");
  return names.empty() ? "" : std::string(names.front().data(), names.front().size());
}

}  // namespace vgm
