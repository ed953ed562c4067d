#include "dashboard/server.h"

#include <httplib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/data_file.h"
#include "core/error.h"
#include "dashboard/api.h"
#include "dashboard/rollout_video.h"

namespace edac::dashboard {

namespace {

// What the page is made of: hand-written files under web/public/ and the bundle that
// `npm run build` writes from the pinned packages into web/dist/ (docs/dashboard.md).
struct Asset {
  std::string url, file, content_type, body;
};

std::vector<Asset> load_assets() {
  std::vector<Asset> assets = {
      {"/", "web/public/index.html", "text/html; charset=utf-8", ""},
      {"/assets/style.css", "web/public/style.css", "text/css; charset=utf-8", ""},
      {"/assets/dashboard.js", "web/dist/dashboard.js", "text/javascript; charset=utf-8", ""},
  };
  for (Asset& a : assets) {
    const std::string path = data_file(a.file);
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    require(static_cast<bool>(in) || in.eof(), "cannot read the dashboard's " + path);
    a.body = bytes.str();
  }
  return assets;
}

void reply(httplib::Response& res, const Response& r) {
  // A 200 is left to httplib, which makes it 206 Partial Content for a range request (a
  // browser's <video>, a resumed download): a part sent as 200 reads as the whole file.
  if (r.status != 200) res.status = r.status;
  res.set_header("Cache-Control", "no-store");  // runs change while they train
  if (r.file.empty()) {
    res.set_content(r.body, r.content_type.c_str());
    return;
  }
  // Streamed from the file in pieces: a checkpoint or an events file is not held in memory.
  // The size is taken once; a file that shrinks meanwhile ends the response early.
  auto in = std::make_shared<std::ifstream>(r.file, std::ios::binary);
  std::error_code ec;
  const auto size = std::filesystem::file_size(r.file, ec);
  if (!*in || ec) {
    res.status = 404;
    res.set_content(R"({"error":"not found"})", "application/json");
    return;
  }
  res.set_content_provider(static_cast<std::size_t>(size), r.content_type.c_str(),
                           [in](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                             char buffer[1 << 16];
                             in->clear();
                             in->seekg(static_cast<std::streamoff>(offset));
                             const std::size_t want = std::min(length, sizeof buffer);
                             in->read(buffer, static_cast<std::streamsize>(want));
                             const std::streamsize got = in->gcount();
                             if (got <= 0) return false;
                             sink.write(buffer, static_cast<std::size_t>(got));
                             return true;
                           });
}

bool is_loopback(const std::string& host) { return host == "127.0.0.1" || host == "localhost" || host == "::1"; }

// With the server on a loopback address, a request must name a loopback host: a web page
// elsewhere that points its own host name at 127.0.0.1 (DNS rebinding) gets a 403, not the runs.
// Any port, since an SSH tunnel (ssh -L 9000:localhost:8787) has the browser name its own.
bool host_header_allowed(const std::string& header) {
  for (const std::string name : {"127.0.0.1", "localhost", "[::1]"}) {
    if (header.compare(0, name.size(), name) != 0) continue;
    const std::string rest = header.substr(name.size());
    if (rest.empty()) return true;
    if (rest[0] == ':' && rest.size() > 1 && rest.find_first_not_of("0123456789", 1) == std::string::npos) return true;
  }
  return false;
}

// POST /api/curves's body: {"metric": M, "group_by": K, "runs": [ID...]}, each optional.
std::optional<std::string> parse_curves_body(const std::string& body, std::string& metric, std::string& group_by,
                                             std::vector<std::string>& ids) {
  const nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return "the body is not a JSON object";
  for (const auto& [key, value] : j.items()) {
    if (key == "metric" || key == "group_by") {
      if (!value.is_string()) return "\"" + key + "\" must be a string";
      (key == "metric" ? metric : group_by) = value.get<std::string>();
    } else if (key == "runs") {
      if (!value.is_array()) return "\"runs\" must be a list of run ids";
      for (const auto& id : value) {
        if (!id.is_string()) return "\"runs\" must be a list of run ids";
        ids.push_back(id.get<std::string>());
      }
    } else {
      return "unknown key \"" + key + "\" (metric, group_by, runs)";
    }
  }
  return std::nullopt;
}

}  // namespace

struct Server::Impl {
  ServerOptions options;
  httplib::Server http;
  std::vector<Asset> assets;
  int port = 0;
};

Server::Server(const ServerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  s.assets = load_assets();
  // A worker per open connection: 50 clients keeping their connections alive are 50 at once.
  s.http.new_task_queue = [] { return new httplib::ThreadPool(64); };
  s.http.set_keep_alive_timeout(2);
  s.http.set_read_timeout(10);
  s.http.set_write_timeout(10);
  s.http.set_payload_max_length(1 << 20);  // only POST /api/curves has a body: a list of run ids
  // SO_REUSEADDR only: httplib's default SO_REUSEPORT would let a second dashboard share the
  // port silently, each answering a random half of the requests.
  s.http.set_socket_options([](socket_t sock) {
    int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });

  for (const Asset& a : s.assets) {
    const Asset* asset = &a;
    s.http.Get(a.url, [asset](const httplib::Request&, httplib::Response& res) {
      res.set_content(asset->body, asset->content_type.c_str());
    });
  }
  const std::string root = options.runs_root;
  s.http.Get("/api/runs", [root](const httplib::Request&, httplib::Response& res) { reply(res, runs_response(root)); });
  s.http.Get("/api/curves", [root](const httplib::Request& req, httplib::Response& res) {
    std::vector<std::string> ids;
    for (std::size_t i = 0; i < req.get_param_value_count("run"); ++i) ids.push_back(req.get_param_value("run", i));
    reply(res, curves_response(root, req.get_param_value("metric"), req.get_param_value("group_by"), ids));
  });
  s.http.Post("/api/curves", [root](const httplib::Request& req, httplib::Response& res) {
    std::string metric, group_by;
    std::vector<std::string> ids;
    if (const auto problem = parse_curves_body(req.body, metric, group_by, ids))
      return reply(res, error_json(400, "POST /api/curves: " + *problem));
    reply(res, curves_response(root, metric, group_by, ids));
  });
  s.http.Get("/api/sweeps", [root](const httplib::Request&, httplib::Response& res) { reply(res, sweeps_response(root)); });
  s.http.Get("/api/report", [root](const httplib::Request& req, httplib::Response& res) {
    reply(res, report_response(root, req.get_param_value("id")));
  });
  s.http.Get("/api/pose", [](const httplib::Request& req, httplib::Response& res) {
    std::map<std::string, std::string> angles;
    for (const auto& [key, value] : req.params)
      if (key != "env") angles[key] = value;
    reply(res, pose_response(req.get_param_value("env"), angles));
  });
  s.http.Get("/api/rollout", [root](const httplib::Request& req, httplib::Response& res) {
    reply(res, rollout_response(root, req.get_param_value("run"), req.get_param_value("checkpoint"),
                                req.get_param_value("seed")));
  });
  s.http.Get("/api/critics", [root](const httplib::Request& req, httplib::Response& res) {
    reply(res, critics_response(root, req.get_param_value("run"), req.get_param_value("checkpoint"),
                                req.get_param_value("row"), req.get_param_value("dim")));
  });
  s.http.Get("/api/rollout/video", [root](const httplib::Request& req, httplib::Response& res) {
    reply(res, rollout_video_response(root, req.get_param_value("run"), req.get_param_value("checkpoint"),
                                      req.get_param_value("seed")));
  });
  // Matched against the decoded path, so %2e%2e arrives here as "..", and is refused there.
  s.http.Get(R"(/files/(.*))", [root](const httplib::Request& req, httplib::Response& res) {
    reply(res, file_response(root, req.matches[1]));
  });
  s.http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) res.set_content(res.status == 404 ? R"({"error":"not found"})" : R"({"error":"bad request"})", "application/json");
  });
  s.http.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string message = "internal error";
    try {
      std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      message = e.what();
    } catch (...) {
    }
    res.status = 500;
    res.set_content(nlohmann::json{{"error", message}}.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                    "application/json");
  });

  errno = 0;
  if (options.port == 0) {
    s.port = s.http.bind_to_any_port(options.host);
  } else {
    s.port = s.http.bind_to_port(options.host, options.port) ? options.port : -1;
  }
  if (s.port <= 0) {
    const int err = errno;
    std::string message = "cannot listen on " + options.host + " port " + std::to_string(options.port);
    message += err == EADDRINUSE ? std::string(": the port is in use (another dashboard?); choose another with --port")
               : err != 0         ? ": " + std::string(std::strerror(err))
                                  : std::string(": the host is not an address of this machine, or the port is in use");
    throw Error(message);
  }
  if (is_loopback(options.host)) {
    s.http.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
      if (host_header_allowed(req.get_header_value("Host"))) return httplib::Server::HandlerResponse::Unhandled;
      res.status = 403;
      res.set_content(R"({"error":"this dashboard answers only requests whose Host is 127.0.0.1 or localhost"})",
                      "application/json");
      return httplib::Server::HandlerResponse::Handled;
    });
  }
}

Server::~Server() = default;

int Server::port() const { return impl_->port; }

void Server::run() { impl_->http.listen_after_bind(); }

void Server::stop() { impl_->http.stop(); }

}  // namespace edac::dashboard
