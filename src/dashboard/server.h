// The dashboard's HTTP server (cpp-httplib): the page, its script and style, the JSON API
// (api.h) and the runs' files, read-only, for many clients at once.
#pragma once
#include <memory>
#include <string>

namespace edac::dashboard {

struct ServerOptions {
  std::string runs_root = "runs";
  std::string host = "127.0.0.1";
  int port = 8787;  // 0: any free port (tests)
};

class Server {
 public:
  // Loads the page's files (web/ through edac::data_file) and binds the port. Throws
  // edac::Error naming the host and port when it cannot bind (in use, not allowed), or the
  // file that is missing.
  explicit Server(const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;  // the bound port
  // Answers requests until stop() is called (from any thread).
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace edac::dashboard
