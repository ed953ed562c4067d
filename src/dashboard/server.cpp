#include "dashboard/server.h"

#include <httplib.h>
#include <stdlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/data_file.h"
#include "core/error.h"
#include "dashboard/api.h"
#include "render/episode_video.h"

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
  res.status = r.status;
  res.set_content(r.body, r.content_type.c_str());
  res.set_header("Cache-Control", "no-store");  // runs change while they train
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
  s.http.set_payload_max_length(1 << 16);  // a GET needs no body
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
  // The rollout viewer's video: the same episode rendered by MuJoCo (edac render's code) into a
  // temporary file, never into the run.
  s.http.Get("/api/rollout/video", [root](const httplib::Request& req, httplib::Response& res) {
    auto target = rollout_target(root, req.get_param_value("run"), req.get_param_value("checkpoint"), req.get_param_value("seed"));
    if (auto* error = std::get_if<Response>(&target)) return reply(res, *error);
    const RolloutTarget& t = std::get<RolloutTarget>(target);
    std::string folder = (std::filesystem::temp_directory_path() / "edac-video-XXXXXX").string();
    if (!::mkdtemp(folder.data())) return reply(res, error_json(500, "cannot make a temporary folder"));
    render::VideoOptions video;
    video.policy_file = t.checkpoint_path;
    video.env = t.run.config.env_name;
    video.out = folder + "/rollout.mp4";
    video.width = 480;
    video.height = 320;
    video.seed = t.seed;
    Response answer;
    try {
      render::write_episode_video(video);
      std::ifstream in(video.out, std::ios::binary);
      std::ostringstream bytes;
      bytes << in.rdbuf();
      answer = {200, "video/mp4", bytes.str()};
    } catch (const Error& e) {
      answer = error_json(400, e.what());
    }
    std::error_code ec;
    std::filesystem::remove_all(folder, ec);
    reply(res, answer);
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
}

Server::~Server() = default;

int Server::port() const { return impl_->port; }

void Server::run() { impl_->http.listen_after_bind(); }

void Server::stop() { impl_->http.stop(); }

}  // namespace edac::dashboard
