// The routes of classes (server/classes.hpp): the teacher's, with the
// class's token as "Authorization: Bearer <token>"; a student's join by
// code; and what a student's page reads of its class.
#include "io/experiment.hpp"
#include "server/archive.hpp"
#include "server/route_util.hpp"
#include "server/routes.hpp"
#include "server/views.hpp"

namespace usv::server {
namespace {

const std::string kClass = R"(/api/classes/([0-9a-f]+))";

}  // namespace

void add_class_routes(http::Transport& http, const RouteContext& c) {
  Service* const svc = &c.service;
  // A teacher's operation on the class in the path: `op` with the class's
  // id, the bearer token and the body.
  auto teacher = [&http, svc](const char* method, const std::string& path, bool allow_empty, auto op) {
    http.route(method, path, [svc, allow_empty, op](const Request& req, Response& res) {
      with_body(req, res, allow_empty, [&](const json& body) { op(svc->classes(), req.matches[1], bearer(req), body, res); });
    });
  };
  auto with_tiles = [](const ClassView& v) { return class_json(v, true); };

  http.route("POST", "/api/classes", [svc](const Request& req, Response& res) {
    with_body(req, res, false, [&](const json& body) {
      auto r = parse_new_class(body, svc->options().defaults);
      if (!r) return send_error(res, r.error());
      if (!r->lesson.empty()) {
        auto lesson = svc->lesson(r->lesson);
        if (!lesson) return send_error(res, lesson.error());
        r->setup = std::move(*lesson);
      }
      answer(res, svc->classes().create(std::move(*r)), 201, [](const CreatedClass& created) {
        json a = class_json(created.view, true);
        a["token"] = created.token;  // only the teacher ever sees it
        a["join"] = "/?join=" + created.view.code;
        return a;
      });
    });
  });
  teacher("GET", kClass, true, [](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
    const auto v = cl.view(id, token);
    if (!v) return send_error(res, v.error());
    res.set_content(class_view_text(*v), "application/json");
  });
  teacher("DELETE", kClass, true, [](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
    const auto done = cl.end(id, token);
    if (!done) return send_error(res, done.error());
    res.status = 204;
  });
  teacher("POST", kClass + "/control", false,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json& body, Response& res) {
            auto r = parse_control(body);
            if (!r) return send_error(res, r.error());
            answer(res, cl.control(id, token, *r, Clock::now()), 200, with_tiles);
          });
  teacher("PATCH", kClass + "/params", false,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json& body, Response& res) {
            answer(res, cl.push(id, token, body), 200, with_tiles);
          });
  teacher("POST", kClass + "/notes", false,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json& body, Response& res) {
            auto r = parse_note(body);
            if (!r) return send_error(res, r.error());
            answer(res, cl.note(id, token, *r, Clock::now()), 200, with_tiles);
          });
  teacher("PUT", kClass + "/challenge", false,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json& body, Response& res) {
            auto ch = parse_challenge(body);
            if (!ch) return send_error(res, ch.error());
            answer(res, cl.set_challenge(id, token, std::move(*ch)), 200, with_tiles);
          });
  teacher("DELETE", kClass + "/challenge", true,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
            answer(res, cl.set_challenge(id, token, std::nullopt), 200, with_tiles);
          });
  teacher("PUT", kClass + "/spotlight", false,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json& body, Response& res) {
            if (body.size() != 1 || !body.contains("student") || !body["student"].is_string()) {
              return send_error(res, Error::invalid("Send {\"student\": a student's id}.", "student"));
            }
            answer(res, cl.spotlight(id, token, body["student"]), 200, with_tiles);
          });
  teacher("DELETE", kClass + "/spotlight", true,
          [with_tiles](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
            answer(res, cl.spotlight(id, token, ""), 200, with_tiles);
          });
  teacher("GET", kClass + "/results\\.csv", true,
          [](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
            const auto v = cl.view(id, token, true);
            if (!v) return send_error(res, v.error());
            res.set_header("Content-Disposition", "attachment; filename=\"usv-class-" + id + "-results.csv\"");
            res.set_content(class_results_csv(*v), "text/csv");
          });
  teacher("GET", kClass + "/experiments\\.zip", true,
          [](Classes& cl, const std::string& id, const std::string& token, const json&, Response& res) {
            const auto xs = cl.experiments(id, token);
            if (!xs) return send_error(res, xs.error());
            const std::vector<ArchiveFile> files = class_archive_files(*xs);
            std::string error;
            const std::string zip = zip_of(files, error);
            if (zip.empty()) return send_error(res, Error::of(ErrorKind::kBusy, "The archive could not be made: " + error));
            res.set_header("Content-Disposition", "attachment; filename=\"usv-class-" + id + "-experiments.zip\"");
            res.set_content(zip, "application/zip");
          });

  // A student joins with the class's code: a session of their own.
  http.route("POST", "/api/join", [svc, proxy = c.proxy](const Request& req, Response& res) {
    with_body(req, res, false, [&](const json& body) {
      auto r = parse_join(body);
      if (!r) return send_error(res, r.error());
      answer(res, svc->classes().join(*r, client_address(req, proxy), Clock::now()), 201, [](const Joined& j) {
        json a = detail_json(j.session->view());
        if (!j.token.empty()) a["token"] = j.token;
        a["stream"] = "/api/sessions/" + j.session->id() + "/stream";
        a["class"] = student_class_json(j.student_view);
        a["student"] = j.student;
        a["name"] = j.name;
        return a;
      });
    });
  });
  http.route("GET", R"(/api/sessions/([0-9a-f]+)/class)", [svc](const Request& req, Response& res) {
    answer(res, svc->classes().of_session(req.matches[1]), 200, student_class_json);
  });
}

}  // namespace usv::server
