// vgm-review: the review client (docs/review.md). With --sheet it draws one target's review
// sheet to a PNG or PDF without a display and exits; otherwise it opens the window.
// Exit codes as vgmctl's: 0 ok, 2 bad usage or input, 5 a refused token, 1 anything else.
#include <CLI/CLI.hpp>
#include <QApplication>
#include <QTabWidget>
#include <QTimer>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "vgm/client/tls_flags.h"
#include "vgm/common/command_line.h"
#include "vgm/review/main_window.h"
#include "vgm/review/render.h"
#include "vgm/rpc/grpc_status.h"

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50060";  // deploy/ground.json's listen address
  std::string token;
  if (const char* env = std::getenv("VGM_TOKEN")) token = env;
  int timeout_ms = 10000;
  int refresh_ms = 5000;
  int64_t sheet_target = 0;
  std::string out;
  size_t cache_mib = 512;
  std::string screenshots;
  int64_t select_target = 0;
  CLI::App app("vgm-review: review targets, proposals and plans on vgm-groundd");
  app.add_option("--server", server, "vgm-groundd address HOST:PORT")->capture_default_str();
  app.add_option("--token", token, "your bearer token (env VGM_TOKEN)");
  vgm::TlsOptions tls;
  vgm::client::AddTlsFlags(app, &tls);
  app.add_option("--timeout-ms", timeout_ms, "deadline of each call")
      ->check(CLI::Range(100, 600000))
      ->capture_default_str();
  app.add_option("--refresh-ms", refresh_ms, "how often the window reloads (0: never)")
      ->check(CLI::Range(0, 3600000))
      ->capture_default_str();
  app.add_option("--cache-mib", cache_mib, "decoded images kept in memory")
      ->check(CLI::Range(16, 65536))
      ->capture_default_str();
  auto* sheet = app.add_option("--sheet", sheet_target, "draw this target's review sheet and exit")
                    ->check(CLI::PositiveNumber);
  app.add_option("--out", out, "the sheet's file: .png or .pdf")->needs(sheet);
  sheet->needs("--out");
  app.add_option("--target", select_target, "open with this target selected")
      ->check(CLI::PositiveNumber);
  app.add_option("--screenshots", screenshots,
                 "write the window (one PNG per tab) into this folder once loaded, then exit")
      ->excludes(sheet);
  if (auto exit = vgm::ParseCommandLine<CLI::ParseError>(app, argc, argv)) return *exit;
  if (token.empty() && tls.cert.empty()) {
    std::fprintf(stderr,
                 "vgm-review: no credential: set VGM_TOKEN or pass --token, or give a client "
                 "certificate (--tls-cert, --tls-key)\n");
    return 2;
  }
  auto credentials = vgm::MakeChannelCredentials(tls, server, "--tls-ca");
  if (!credentials.ok()) {
    std::fprintf(stderr, "vgm-review: %s\n", credentials.status().message().c_str());
    return 2;
  }

  vgm::review::GroundApi api(server, token, timeout_ms, *credentials);
  vgm::review::ImageCache cache(cache_mib << 20);
  if (sheet_target != 0) {
    // No window: the offscreen platform unless the caller chose one.
    if (std::getenv("QT_QPA_PLATFORM") == nullptr) setenv("QT_QPA_PLATFORM", "offscreen", 1);
    QApplication qt(argc, argv);
    vgm::review::LoadRequest request;
    request.target_id = sheet_target;
    request.audit = false;
    const auto data = vgm::review::LoadReview(api, cache, request);
    if (!data.ok()) {
      std::fprintf(stderr, "vgm-review: %s\n", vgm::review::Describe(data.status, server).c_str());
      return vgm::ExitCode(data.status);
    }
    QString error;
    if (!vgm::review::WriteSheet(data.value, QString::fromStdString(out), &error)) {
      std::fprintf(stderr, "vgm-review: %s\n", error.toStdString().c_str());
      return 2;
    }
    std::printf("%s\n", out.c_str());
    return 0;
  }
  QApplication qt(argc, argv);
  vgm::review::MainWindow window(&api, &cache, screenshots.empty() ? refresh_ms : 0);
  window.show();
  if (select_target != 0) window.SelectTarget(select_target);
  if (!screenshots.empty()) {
    // Polls until the window's calls are done, then grabs each tab and quits.
    auto* poll = new QTimer(&window);
    QObject::connect(poll, &QTimer::timeout, &window, [&] {
      if (!window.Idle()) return;
      poll->stop();
      if (window.data().status.user().empty()) {  // nothing loaded: no picture of an error
        std::fprintf(stderr, "vgm-review: %s\n", window.message().toStdString().c_str());
        QApplication::exit(1);
        return;
      }
      auto* tabs = window.findChild<QTabWidget*>("tabs");
      std::filesystem::create_directories(screenshots);
      for (int i = 0; i < tabs->count(); ++i) {
        tabs->setCurrentIndex(i);
        QString name = tabs->tabText(i).toLower().replace(' ', '_');
        const QString path = QString::fromStdString(screenshots) + "/window_" + name + ".png";
        window.grab().save(path);
        std::printf("%s\n", path.toStdString().c_str());
      }
      QApplication::quit();
    });
    poll->start(100);
  }
  return QApplication::exec();
}
