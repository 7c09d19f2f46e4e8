// The TLS options every ground client takes (vgmctl, vgm-review): flags, or the environment.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdlib>

#include "vgm/rpc/tls.h"

namespace vgm::client {

// --tls-ca, --tls-cert, --tls-key (env VGM_TLS_CA, VGM_TLS_CERT, VGM_TLS_KEY). Without a CA the
// client speaks plaintext, which MakeChannelCredentials allows only to a loopback server.
inline void AddTlsFlags(CLI::App& app, TlsOptions* tls) {
  for (auto [env, out] : {std::pair{"VGM_TLS_CA", &tls->ca},
                          {"VGM_TLS_CERT", &tls->cert},
                          {"VGM_TLS_KEY", &tls->key}}) {
    if (const char* value = std::getenv(env)) *out = value;
  }
  app.add_option("--tls-ca", tls->ca, "CA that signed the server's certificate (env VGM_TLS_CA)");
  app.add_option("--tls-cert", tls->cert, "your client certificate, PEM (env VGM_TLS_CERT)");
  app.add_option("--tls-key", tls->key, "its private key, PEM (env VGM_TLS_KEY)");
}

}  // namespace vgm::client
