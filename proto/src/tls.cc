#include "vgm/rpc/tls.h"

#include <grpcpp/security/credentials.h>
#include <grpcpp/security/server_credentials.h>

#include "vgm/io/text.h"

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
  return grpc::SslServerCredentials(options);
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
