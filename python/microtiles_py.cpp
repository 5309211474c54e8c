// The compiled part of the Python module (microtiles._microtiles): the public API of
// include/microtiles/ with exact numbers as fractions.Fraction (crossing as "p/q" text) and display
// geometry as numpy arrays. python/microtiles/__init__.py adds the conversions from Python numbers.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <optional>
#include <sstream>
#include <streambuf>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "microtiles/decompose.hpp"
#include "microtiles/export.hpp"
#include "microtiles/features.hpp"
#include "microtiles/queries.hpp"
#include "microtiles/rational.hpp"
#include "microtiles/render.hpp"
#include "microtiles/scene.hpp"
#include "microtiles/similar.hpp"
#include "microtiles/progress.hpp"
#include "util/cancel.hpp"
#include "util/held_lines.hpp"
#include "util/text.hpp"

namespace py = pybind11;
using namespace microtiles;

namespace {

// ---- exact numbers ----

py::object fraction(const Rational& q) {
  static py::handle cls =
      py::object(py::module_::import("fractions").attr("Fraction")).release();  // lives as long as the process
  return cls(to_string(q));
}

// str or os.PathLike, as open() takes them.
std::string fspath(const py::object& path) {
  return py::module_::import("os").attr("fspath")(path).cast<std::string>();
}

py::tuple fractions3(const Vec3& v) { return py::make_tuple(fraction(v.x), fraction(v.y), fraction(v.z)); }

// In the words of the mesh readers (src/io/mesh_formats.cpp parse_coord): "WHERE: invalid number
// '1.2.3'", "WHERE: coordinate '1e9999' out of the supported range (...)".
Rational parse_exact(const std::string& text, const std::string& where) {
  RationalParse why = RationalParse::Ok;
  if (auto q = parse_rational(text, {}, &why)) return *q;
  const std::string quoted = "'" + text + "'";
  if (why == RationalParse::OutOfRange) throw InputError(where + "coordinate " + quoted + " " + rational_problem(text));
  std::string lower = text.substr(0, 8);
  for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
  const bool nonfinite = lower.find("nan") != std::string::npos || lower.find("inf") != std::string::npos;
  throw InputError(where + (nonfinite ? "non-finite coordinate " : "invalid number ") + quoted);
}

// ---- errors: the CLI's one-line messages (apps/microtiles.cpp) as Python exceptions ----

// A write target that cannot be written (no such folder, permission, disk full) is an OSError in
// Python, whichever of InputError / OutputError the library reports it as.
template <class F>
auto as_os_error(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw OutputError(e.what());
  }
}

// ---- long calls: GIL released, Ctrl-C honoured, library warnings as Python warnings ----

PyObject* g_warning = nullptr;  // microtiles.MicrotilesWarning

// std::cerr while a call runs: held, and turned into Python warnings afterwards.
class HeldCerr : public HeldLines {
 public:
  HeldCerr() : old_(std::cerr.rdbuf(this)) {}
  ~HeldCerr() override { std::cerr.rdbuf(old_); }

 private:
  std::streambuf* old_;
};

// One library call at a time: std::cerr and the stop flag are process-wide.
std::mutex g_call;

void emit_warnings(const std::vector<std::string>& lines) {
  for (std::string w : lines) {
    if (w.rfind("warning: ", 0) == 0) w = w.substr(9);
    if (PyErr_WarnEx(g_warning, w.c_str(), 2) != 0) throw py::error_already_set();  // warnings as errors
  }
}

// Library progress (include/microtiles/progress.hpp) as events for a Python callback: recorded by
// the library's threads, delivered by the calling thread with the GIL held (run_long). Updates of
// one stage between two deliveries are coalesced into the latest.
struct ProgressEvent {
  std::string stage;
  long long done = 0, total = 0;
  bool finished = false;
};

class ProgressEvents : public ProgressSink {
 public:
  void begin(const std::string& stage, long long total) override {
    std::lock_guard<std::mutex> lock(m_);
    finish_locked();
    current_ = {stage, 0, total, false};
    active_ = true;
    events_.push_back(current_);
  }
  void update(long long done) override {
    std::lock_guard<std::mutex> lock(m_);
    if (!active_ || done <= current_.done) return;
    current_.done = done;
    if (!events_.empty() && events_.back().stage == current_.stage && !events_.back().finished)
      events_.back() = current_;
    else
      events_.push_back(current_);
  }
  void end() override {
    std::lock_guard<std::mutex> lock(m_);
    finish_locked();
  }
  std::vector<ProgressEvent> take() {
    std::lock_guard<std::mutex> lock(m_);
    std::vector<ProgressEvent> out;
    out.swap(events_);
    return out;
  }

 private:
  void finish_locked() {
    if (!active_) return;
    active_ = false;
    current_.finished = true;
    events_.push_back(current_);
  }
  std::mutex m_;
  ProgressEvent current_;
  bool active_ = false;
  std::vector<ProgressEvent> events_;
};

// microtiles.set_progress: a callable or None. Never destroyed: no reference is dropped after the
// interpreter has gone.
py::object& progress_callback() {
  static auto* callback = new py::object(py::none());
  return *callback;
}

void deliver(ProgressEvents& events) {
  if (progress_callback().is_none()) return;
  for (const ProgressEvent& e : events.take()) progress_callback()(e.stage, e.done, e.total, e.finished);
}

// Runs f() on a worker thread while this one, the GIL released, checks every 0.1 s for Ctrl-C
// (Python runs signal handlers only in the main thread, and only when asked with the GIL held).
// Ctrl-C asks the engine to stop (src/util/cancel.hpp), waits for it to unwind and raises
// KeyboardInterrupt; the result, if any, is dropped.
template <class F>
auto run_long(F&& f) -> decltype(f()) {
  using R = decltype(f());
  std::optional<R> result;
  std::exception_ptr error;
  std::vector<std::string> warnings;
  PyObject *kb_type = nullptr, *kb_value = nullptr, *kb_trace = nullptr;
  ProgressEvents events;
  const bool report = !progress_callback().is_none();
  std::exception_ptr callback_error;
  {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> lock(g_call);
    HeldCerr held;
    if (report) set_progress_sink(&events);
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    std::thread worker([&] {
      try {
        result.emplace(f());
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> l(m);
      done = true;
      cv.notify_one();
    });
    std::unique_lock<std::mutex> l(m);
    while (!cv.wait_for(l, std::chrono::milliseconds(100), [&] { return done; })) {
      if (kb_type) continue;
      l.unlock();
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          PyErr_Fetch(&kb_type, &kb_value, &kb_trace);
          request_stop();
        } else if (report && !callback_error) {
          try {
            deliver(events);
          } catch (...) {  // the callback raised: stop the call and raise that
            callback_error = std::current_exception();
            request_stop();
          }
        }
      }
      l.lock();
    }
    l.unlock();
    worker.join();
    if (report) set_progress_sink(nullptr);
    if (kb_type || callback_error) clear_stop();
    warnings = held.take();
  }
  if (callback_error) std::rethrow_exception(callback_error);
  if (report && !kb_type) deliver(events);  // what came after the last poll
  if (kb_type) {
    PyErr_Restore(kb_type, kb_value, kb_trace);
    throw py::error_already_set();
  }
  emit_warnings(warnings);
  if (error) std::rethrow_exception(error);
  return std::move(*result);
}

// ---- threads ----

int all_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) > 0) return CPU_COUNT(&set);
  const unsigned n = std::thread::hardware_concurrency();
  return n > 0 ? int(n) : 1;
}

// 0: every core; more than the cores: the cores, with the CLI's warning.
int thread_count(int requested) {
  if (requested < 0) throw InputError("threads must be >= 0 (0: every core)");
  const int cores = all_cores();
  if (requested == 0) return cores;
  if (requested > cores) {
    const std::string w =
        "threads=" + std::to_string(requested) + ": using " + std::to_string(cores) + ", the number of cores";
    if (PyErr_WarnEx(g_warning, w.c_str(), 2) != 0) throw py::error_already_set();
    return cores;
  }
  return requested;
}

// ---- options ----

// r as the CLI takes it: --r (absolute) or --r-rel (of `reference`'s bounding-box diagonal).
Options make_options(const Scene& reference, const std::string& r, const std::string& r_rel, bool oriented,
                     bool reflections, int threads, const std::string& rel_suffix) {
  Options o;
  o.threads = thread_count(threads);
  if (!r.empty()) {
    o.r2 = radius_squared(r);
    o.r_text = r;
  } else {
    o.r2 = radius_squared_relative(r_rel, extract_features(reference).diag2);
    o.r_text = "rel:" + r_rel + rel_suffix;
  }
  o.oriented = oriented;
  o.reflections = reflections;
  return o;
}

// A decomposition and what is derived from it on demand (the tile triangles, the JSON).
struct PyDecomposition {
  Decomposition d;
  std::optional<TriangleSoup> soup;
  std::optional<std::string> json;

  const TriangleSoup& tiles() {
    if (!soup) {
      py::gil_scoped_release nogil;
      soup = tile_soup(d);
    }
    return *soup;
  }
  const std::string& json_text() {
    if (!json) {
      std::ostringstream out;
      write_json(d, out);
      json = out.str();
    }
    return *json;
  }
};
using DecompositionPtr = std::shared_ptr<PyDecomposition>;

DecompositionPtr wrap(Decomposition d) {
  auto p = std::make_shared<PyDecomposition>();
  p->d = std::move(d);
  return p;
}

struct PySimilarity {
  Similarity s;  // s.joint moved into `joint`
  DecompositionPtr joint;
};

// ---- numpy ----

template <class T, size_t N, class Src>
py::array_t<T> rows(const std::vector<std::array<Src, N>>& v) {
  py::array_t<T> a({py::ssize_t(v.size()), py::ssize_t(N)});
  auto w = a.template mutable_unchecked<2>();
  for (size_t i = 0; i < v.size(); ++i)
    for (size_t k = 0; k < N; ++k) w(py::ssize_t(i), py::ssize_t(k)) = T(v[i][k]);
  return a;
}

template <class T, class Src>
py::array_t<T> column(const std::vector<Src>& v) {
  py::array_t<T> a(py::ssize_t(v.size()));
  auto w = a.template mutable_unchecked<1>();
  for (size_t i = 0; i < v.size(); ++i) w(py::ssize_t(i)) = T(v[i]);
  return a;
}

py::array_t<double> scene_vertices(const Scene& s) {
  std::vector<std::array<double, 3>> v;
  v.reserve(s.vertices().size());
  for (const Vec3& p : s.vertices()) v.push_back(p.to_double());
  return rows<double>(v);
}

// ---- rendering ----

RenderOptions render_options(const py::object& view, const py::object& size, const std::string& color,
                             const py::object& highlight, int supersample, bool legend) {
  RenderOptions ro;
  ro.views.clear();
  if (py::isinstance<py::str>(view)) {
    const std::string list = view.cast<std::string>();
    for (size_t start = 0;;) {
      const size_t comma = list.find(',', start);
      ro.views.push_back(list.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  } else {
    ro.views = view.cast<std::vector<std::string>>();
  }
  if (py::isinstance<py::str>(size)) {
    const auto wh = parse_size(size.cast<std::string>());
    ro.width = wh[0];
    ro.height = wh[1];
  } else {
    const auto wh = size.cast<std::array<int, 2>>();
    ro.width = wh[0];
    ro.height = wh[1];
  }
  ro.color = color;
  if (py::isinstance<py::int_>(highlight)) {
    ro.highlight = highlight.cast<int>();
    if (ro.highlight < 0) throw InputError("highlight must be a class id >= 0");
  } else if (!highlight.is_none()) {
    ro.highlight_classes = highlight.cast<std::vector<int>>();
  }
  ro.supersample = supersample;
  ro.legend = legend;
  return ro;
}

void check_highlight(const Decomposition& d, const RenderOptions& ro) {
  std::vector<int> asked = ro.highlight_classes;
  if (ro.highlight >= 0) asked.push_back(ro.highlight);
  for (int c : asked)
    if (c < 0 || c >= int(d.classes.size()))
      throw InputError("highlight " + std::to_string(c) + ": no such class (the decomposition has classes 0.." +
                       std::to_string(int(d.classes.size()) - 1) + ")");
}

py::array_t<uint8_t> image_array(const Image& im) {
  py::array_t<uint8_t> a({py::ssize_t(im.height), py::ssize_t(im.width), py::ssize_t(3)});
  std::copy(im.rgb.begin(), im.rgb.end(), a.mutable_data());
  return a;
}

Image render_decomposition(PyDecomposition& p, const RenderOptions& ro) {
  check_highlight(p.d, ro);
  const TriangleSoup& soup = p.tiles();
  if (soup.triangles.empty())
    throw InputError(
        "the decomposition carries no tile geometry (read from decomposition.json): "
        "render its folder with microtiles.render_png(DIR, PNG)");
  return run_long([&] { return render(soup, ro); });
}

#define MICROTILES_RENDER_ARGS                                                                       \
  py::arg("view") = "iso", py::arg("size") = py::make_tuple(1600, 1200), py::arg("color") = "class", \
  py::arg("highlight") = py::none(), py::arg("supersample") = 3, py::arg("legend") = true

// ---- small value types ----

py::list motion_rotation(const RigidMotion& m) {
  py::list rows;
  for (int r = 0; r < 3; ++r)
    rows.append(py::make_tuple(fraction(m.R[3 * r]), fraction(m.R[3 * r + 1]), fraction(m.R[3 * r + 2])));
  return rows;
}

// Numbers.
void bind_numbers(py::module_& m) {
  m.def(
      "_set_progress", [](py::object callback) { progress_callback() = std::move(callback); }, py::arg("callback"),
      "callback(stage, done, total, finished) for the stages of every long call, or None.");
  m.def(
      "_exact", [](const std::string& text) { return fraction(parse_exact(text, "")); }, py::arg("text"),
      "The exact value of a decimal or p/q text, as the mesh readers parse it.");
}

// Scene.
void bind_scene(py::module_& m) {
  py::class_<Scene>(m, "Scene", "A triangle mesh with exact rational vertices (SPEC §1).")
      .def_static(
          "load",
          [](const py::object& path) {
            const std::string f = fspath(path);
            return run_long([&] { return Scene::load(f); });
          },
          py::arg("path"), "Reads OFF, OBJ, PLY or STL; raises ValueError with the CLI's message.")
      .def_static(
          "_from_exact",
          [](const std::vector<std::array<std::string, 3>>& text, const std::vector<std::array<int, 3>>& triangles) {
            std::vector<Vec3> v;
            v.reserve(text.size());
            for (size_t i = 0; i < text.size(); ++i) {
              const std::string what = "scene: vertex " + std::to_string(i) + ": ";
              v.emplace_back(parse_exact(text[i][0], what), parse_exact(text[i][1], what),
                             parse_exact(text[i][2], what));
            }
            return run_long([&] { return Scene::from_triangles(std::move(v), triangles); });
          },
          py::arg("vertices"), py::arg("triangles"))
      .def_property_readonly("path", &Scene::path)
      .def_property_readonly("vertex_count", [](const Scene& s) { return s.vertices().size(); })
      .def_property_readonly("triangle_count", [](const Scene& s) { return s.triangles().size(); })
      .def_property_readonly("V", &scene_vertices, "vertices as float64 (n, 3), for display")
      .def_property_readonly(
          "F", [](const Scene& s) { return rows<int32_t>(s.triangles()); }, "triangles, int32 (m, 3)")
      .def_property_readonly(
          "vertices",
          [](const Scene& s) {
            py::list out;
            for (const Vec3& p : s.vertices()) out.append(fractions3(p));
            return out;
          },
          "the exact vertices, tuples of Fraction")
      .def_property_readonly("dropped_degenerate", &Scene::dropped_degenerate)
      .def_property_readonly("dropped_duplicate", &Scene::dropped_duplicate)
      .def_property_readonly("retriangulated_planes", &Scene::retriangulated_planes)
      .def_property_readonly(
          "diag2", [](const Scene& s) { return fraction(extract_features(s).diag2); },
          "squared bounding-box diagonal (r_rel is relative to its root)")
      .def("__repr__", [](const Scene& s) {
        return "<microtiles.Scene " + (s.path().empty() ? std::string("(arrays)") : s.path()) + ": " +
               std::to_string(s.vertices().size()) + " vertices, " + std::to_string(s.triangles().size()) +
               " triangles>";
      });
}

// Value types of a decomposition.
void bind_value_types(py::module_& m) {
  py::class_<RigidMotion>(m, "Motion", "An exact rigid motion x -> R x + t.")
      .def_property_readonly("rotation", &motion_rotation, "R as 3 rows of 3 Fractions")
      .def_property_readonly(
          "translation", [](const RigidMotion& mo) { return fractions3(mo.t); }, "t as 3 Fractions")
      .def_property_readonly("R",
                             [](const RigidMotion& mo) {
                               py::array_t<double> a({3, 3});
                               for (int i = 0; i < 9; ++i) a.mutable_data()[i] = mo.R[size_t(i)].get_d();
                               return a;
                             })
      .def_property_readonly(
          "t",
          [](const RigidMotion& mo) {
            return column<double>(std::vector<double>({mo.t.x.get_d(), mo.t.y.get_d(), mo.t.z.get_d()}));
          })
      .def_property_readonly("det", [](const RigidMotion& mo) { return fraction(mo.det()); })
      .def_property_readonly("is_identity", &RigidMotion::is_identity)
      .def_property_readonly("is_proper", [](const RigidMotion& mo) { return sgn(mo.det()) > 0; })
      .def("inverse", &RigidMotion::inverse)
      .def(
          "__mul__", [](const RigidMotion& a, const RigidMotion& b) { return a * b; }, "(a * b)(x) = a(b(x))")
      .def("__eq__", [](const RigidMotion& a, const RigidMotion& b) { return a == b; })
      .def("__hash__", [](const RigidMotion& a) { return RigidMotionHash{}(a); })
      .def("__repr__", [](const RigidMotion& mo) { return motion_text(mo); });

  py::class_<TileInstance>(m, "Instance", "A tile instance.")
      .def_readonly("id", &TileInstance::id)
      .def_readonly("cls", &TileInstance::cls, "its class id")
      .def_property_readonly("kind", [](const TileInstance& t) { return std::string(to_string(t.kind)); })
      .def_readonly("motions", &TileInstance::motions, "F_o as ids into Decomposition.motions (discrete only)")
      .def_readonly("images", &TileInstance::images,
                    "images[k]: the instance motions[k] maps this one onto (-1: unknown)")
      .def_property_readonly(
          "direction",
          [](const TileInstance& t) -> py::object {
            return t.direction ? py::object(fractions3(*t.direction)) : py::none();
          },
          "extrusion direction (Fractions), None otherwise")
      .def_readonly("area", &TileInstance::area, "display only")
      .def_readonly("face", &TileInstance::face, "an input triangle the tile meets (-1: unknown)")
      .def_readonly("canonical", &TileInstance::canonical,
                    "compact F_o: a motion mapping the class's representative onto this instance (-1: none)")
      .def("__repr__", [](const TileInstance& t) {
        return "<Instance " + std::to_string(t.id) + ": class " + std::to_string(t.cls) + ", " + to_string(t.kind) +
               ", |F_o| = " + std::to_string(t.motions.size()) + ">";
      });

  py::class_<TileClass>(m, "TileClass", "A tile class.")
      .def_readonly("id", &TileClass::id)
      .def_property_readonly("kind", [](const TileClass& c) { return std::string(to_string(c.kind)); })
      .def_readonly("instances", &TileClass::instances)
      .def_readonly("representative", &TileClass::representative,
                    "compact F_o: the instance τ_0 (-1: the class has no compact form)")
      .def_readonly("stabilizer", &TileClass::stabilizer, "compact F_o: the motions of F_o(τ_0) fixing τ_0 (ids)")
      .def("__repr__", [](const TileClass& c) {
        return "<TileClass " + std::to_string(c.id) + ": " + to_string(c.kind) + ", " +
               std::to_string(c.instances.size()) + " instances>";
      });

  py::class_<TileAdjacency>(m, "Adjacency", "Two instances sharing a border of positive length.")
      .def_readonly("a", &TileAdjacency::a)
      .def_readonly("b", &TileAdjacency::b)
      .def_readonly("length", &TileAdjacency::length)
      .def_readonly("images", &TileAdjacency::images);

  py::class_<QueryResult>(m, "QueryResult", "∩ F_o over some discrete instances.")
      .def_readonly("instances", &QueryResult::instances)
      .def_readonly("motions", &QueryResult::motions)
      .def_readonly("images", &QueryResult::images);

  py::class_<ClassGroup>(m, "ClassGroup", "The permutation group G_τ ≀ S_n of a discrete class.")
      .def_readonly("cls", &ClassGroup::cls)
      .def_readonly("n", &ClassGroup::n)
      .def_readonly("instances", &ClassGroup::instances)
      .def_readonly("representative", &ClassGroup::representative)
      .def_readonly("self_motions", &ClassGroup::self_motions)
      .def_readonly("self_generators", &ClassGroup::self_generators)
      .def_property_readonly("order", [](const ClassGroup& g) { return py::int_(py::str(g.order)); })
      .def_readonly("generators", &ClassGroup::generators)
      .def_readonly("generator_motions", &ClassGroup::generator_motions)
      .def_readonly("generator_kinds", &ClassGroup::generator_kinds)
      .def_readonly("unknown_images", &ClassGroup::unknown_images)
      .def_readonly("consistent", &ClassGroup::consistent)
      .def_readonly("inconsistency", &ClassGroup::inconsistency);

  py::class_<AssemblyRule>(m, "AssemblyRule")
      .def_readonly("class_a", &AssemblyRule::class_a)
      .def_readonly("class_b", &AssemblyRule::class_b)
      .def_property_readonly("kind_a", [](const AssemblyRule& r) { return std::string(to_string(r.kind_a)); })
      .def_property_readonly("kind_b", [](const AssemblyRule& r) { return std::string(to_string(r.kind_b)); })
      .def_readonly("occurrences", &AssemblyRule::occurrences)
      .def_readonly("representative", &AssemblyRule::representative)
      .def_readonly("up_to_motions", &AssemblyRule::up_to_motions);

  py::class_<SlippableBorders>(m, "SlippableBorders")
      .def_readonly("cls", &SlippableBorders::cls)
      .def_property_readonly("kind", [](const SlippableBorders& s) { return std::string(to_string(s.kind)); })
      .def_readonly("bordering_classes", &SlippableBorders::bordering_classes)
      .def_readonly("borders_itself", &SlippableBorders::borders_itself)
      .def_readonly("self_occurrences", &SlippableBorders::self_occurrences);

  py::class_<AssemblyRules>(m, "AssemblyRules", "Assembly rules (paper Sec. 6).")
      .def_readonly("rules", &AssemblyRules::rules)
      .def_readonly("slippable", &AssemblyRules::slippable)
      .def_readonly("same_class_discrete", &AssemblyRules::same_class_discrete)
      .def_readonly("unmatched", &AssemblyRules::unmatched);
}

// Decomposition.
void bind_decomposition(py::module_& m) {
  py::class_<PyDecomposition, DecompositionPtr>(m, "Decomposition", "An exact microtile decomposition.")
      .def_property_readonly("input", [](const PyDecomposition& p) { return p.d.input; })
      .def_property_readonly("method", [](const PyDecomposition& p) { return p.d.method; })
      .def_property_readonly("complete", [](const PyDecomposition& p) { return p.d.complete; })
      .def_property_readonly(
          "r", [](const PyDecomposition& p) { return p.d.options.r_text; }, "r as given (\"rel:F\" for r_rel)")
      .def_property_readonly(
          "r2", [](const PyDecomposition& p) { return fraction(p.d.options.r2); }, "r squared, exact")
      .def_property_readonly("oriented", [](const PyDecomposition& p) { return p.d.options.oriented; })
      .def_property_readonly(
          "fo_lists", [](const PyDecomposition& p) { return p.d.options.fo_lists; },
          "every instance's F_o listed (False: the compact form only; see expand_fo_lists)")
      .def(
          "expand_fo_lists",
          [](PyDecomposition& p) {
            run_long([&] {
              expand_fo_lists(p.d);
              return 0;
            });
          },
          "make every F_o list, its images and the docking images from the compact form (quadratic in repetition)")
      .def_property_readonly("reflections", [](const PyDecomposition& p) { return p.d.options.reflections; })
      .def_property_readonly(
          "classes", [](const PyDecomposition& p) -> const auto& { return p.d.classes; })
      .def_property_readonly(
          "instances", [](const PyDecomposition& p) -> const auto& { return p.d.instances; })
      .def_property_readonly(
          "motions", [](const PyDecomposition& p) -> const auto& { return p.d.motions; })
      .def_property_readonly(
          "adjacency", [](const PyDecomposition& p) -> const auto& { return p.d.adjacency; })
      .def_property_readonly(
          "V", [](PyDecomposition& p) { return rows<double>(p.tiles().vertices); },
          "tile mesh vertices, float64 (n, 3) (tiles.ply's)")
      .def_property_readonly(
          "F", [](PyDecomposition& p) { return rows<int32_t>(p.tiles().triangles); },
          "tile mesh triangles, int32 (m, 3)")
      .def_property_readonly("face_instance", [](PyDecomposition& p) { return column<int32_t>(p.tiles().instance); })
      .def_property_readonly("face_class", [](PyDecomposition& p) { return column<int32_t>(p.tiles().cls); })
      .def_property_readonly(
          "face_rgb", [](PyDecomposition& p) { return rows<uint8_t>(p.tiles().rgb); }, "class colours")
      .def(
          "to_json", [](PyDecomposition& p) { return p.json_text(); }, "decomposition.json's text")
      .def(
          "summary",
          [](const PyDecomposition& p) {
            std::ostringstream out;
            write_summary(p.d, out);
            return out.str();
          },
          "the summary `microtiles decompose` prints")
      .def(
          "write",
          [](PyDecomposition& p, const py::object& dir, bool fo_lists) {
            const std::string d = fspath(dir);
            // Before as_os_error: a compact-only decomposition is bad input (ValueError), not a bad target.
            if (fo_lists && !p.d.options.fo_lists)
              throw InputError("write(fo_lists=True) needs every F_o listed: call expand_fo_lists() first");
            as_os_error([&] {
              return run_long([&] {
                write_decomposition_files(p.d, d, {}, WriteOptions{fo_lists});
                return 0;
              });
            });
          },
          py::arg("dir"), py::arg("fo_lists") = false,
          "DIR/decomposition.json (microtiles/2; fo_lists: every F_o listed too) and DIR/tiles.ply, replaced only "
          "when complete (OSError on failure)")
      .def(
          "render",
          [](PyDecomposition& p, const py::object& view, const py::object& size, const std::string& color,
             const py::object& highlight, int supersample, bool legend) {
            return image_array(
                render_decomposition(p, render_options(view, size, color, highlight, supersample, legend)));
          },
          MICROTILES_RENDER_ARGS, "the picture as uint8 (height, width, 3)")
      .def(
          "render_png",
          [](PyDecomposition& p, const py::object& path, const py::object& view, const py::object& size,
             const std::string& color, const py::object& highlight, int supersample, bool legend) {
            const Image im = render_decomposition(p, render_options(view, size, color, highlight, supersample, legend));
            as_os_error([&] {
              write_png(im, fspath(path));
              return 0;
            });
          },
          py::arg("path"), MICROTILES_RENDER_ARGS,
          "view: iso, front, back, top, bottom, side, left, or several 'iso,top'")
      .def(
          "partial_symmetries",
          [](const PyDecomposition& p, const std::vector<int>& ids) { return partial_symmetries(p.d, ids); },
          py::arg("instances"), "∩ F_o over discrete instances (paper Sec. 3)")
      .def(
          "class_motions", [](const PyDecomposition& p, int cls) { return class_motions(p.d, cls); }, py::arg("cls"),
          "∪ F_o over a class's instances (empty for a slippable class)")
      .def(
          "groups", [](const PyDecomposition& p) { return permutation_groups(p.d); },
          "one ClassGroup per discrete class")
      .def(
          "rules", [](const PyDecomposition& p) { return run_long([&] { return assembly_rules(p.d); }); },
          "assembly rules (paper Sec. 6)")
      .def(
          "rules_json",
          [](const PyDecomposition& p, const std::string& dir) { return rules_json(p.d, assembly_rules(p.d), dir, 1); },
          py::arg("dir") = "", "rules.json's text")
      .def("__repr__", [](const PyDecomposition& p) {
        return "<microtiles.Decomposition " + p.d.input + ": " + std::to_string(p.d.classes.size()) + " classes, " +
               std::to_string(p.d.instances.size()) + " instances, " + std::to_string(p.d.motions.size()) + " motions>";
      });

  m.def(
      "_decompose",
      [](const Scene& scene, const std::string& r, const std::string& r_rel, bool oriented, bool reflections,
         int threads, bool fo_lists) {
        Options o = make_options(scene, r, r_rel, oriented, reflections, threads, "");
        o.fo_lists = fo_lists;
        return wrap(run_long([&] { return decompose(scene, o); }));
      },
      py::arg("scene"), py::arg("r"), py::arg("r_rel"), py::arg("oriented"), py::arg("reflections"),
      py::arg("threads"), py::arg("fo_lists"));

  m.def(
      "read_decomposition",
      [](const py::object& dir) {
        const std::string d = fspath(dir);
        return wrap(run_long([&] { return read_decomposition(d); }));
      },
      py::arg("dir"), "DIR/decomposition.json back (motions, instances, classes; no tile geometry)");

  m.def(
      "render_png",
      [](const py::object& input, const py::object& path, const py::object& view, const py::object& size,
         const std::string& color, const py::object& highlight, int supersample, bool legend) {
        const RenderOptions ro = render_options(view, size, color, highlight, supersample, legend);
        const std::string in = fspath(input), out = fspath(path);
        const Image im = run_long([&] { return render(load_render_input(in), ro); });
        as_os_error([&] {
          write_png(im, out);
          return 0;
        });
      },
      py::arg("input"), py::arg("path"), MICROTILES_RENDER_ARGS,
      "`microtiles render`: a decomposition folder, a tiles.ply or a mesh to a PNG");
}

// Similarity.
void bind_similarity(py::module_& m) {
  py::class_<MissingClass>(m, "MissingClass")
      .def_readonly("cls", &MissingClass::cls)
      .def_property_readonly("kind", [](const MissingClass& c) { return std::string(to_string(c.kind)); })
      .def_readonly("instances", &MissingClass::instances)
      .def_readonly("area", &MissingClass::area);

  py::class_<PySimilarity, std::shared_ptr<PySimilarity>>(m, "Similarity",
                                                          "r-similarity of two shapes (paper Sec. 4-5).")
      .def_readonly("joint", &PySimilarity::joint, "the joint decomposition of A and B moved by offset")
      .def_property_readonly("offset", [](const PySimilarity& p) { return fractions3(p.s.offset); })
      .def_property_readonly("gap", [](const PySimilarity& p) { return fraction(p.s.gap); })
      .def_property_readonly(
          "side", [](const PySimilarity& p) { return p.s.side; }, "per joint instance: 0 = A, 1 = B")
      .def_property_readonly("triangles_a", [](const PySimilarity& p) { return p.s.triangles_a; })
      .def_property_readonly("triangles_b", [](const PySimilarity& p) { return p.s.triangles_b; })
      .def_property_readonly(
          "b_in_a", [](const PySimilarity& p) { return p.s.b_in_a; }, "B ≼ A")
      .def_property_readonly(
          "a_in_b", [](const PySimilarity& p) { return p.s.a_in_b; }, "A ≼ B")
      .def_property_readonly("missing_in_a", [](const PySimilarity& p) { return p.s.missing_in_a; })
      .def_property_readonly("missing_in_b", [](const PySimilarity& p) { return p.s.missing_in_b; })
      .def(
          "to_json",
          [](const PySimilarity& p, const std::string& a, const std::string& b) {
            Similarity s = p.s;
            s.joint = p.joint->d;
            return similarity_json(s, a, b, 1);
          },
          py::arg("a") = "A", py::arg("b") = "B", "similarity.json's text");

  m.def(
      "_similar",
      [](const Scene& a, const Scene& b, const std::string& r, const std::string& r_rel, bool oriented,
         bool reflections, int threads) {
        const Options o = make_options(a, r, r_rel, oriented, reflections, threads, " of A's diagonal");
        auto p = std::make_shared<PySimilarity>();
        p->s = run_long([&] { return r_similarity(a, b, o); });
        p->joint = wrap(std::move(p->s.joint));
        return p;
      },
      py::arg("a"), py::arg("b"), py::arg("r"), py::arg("r_rel"), py::arg("oriented"), py::arg("reflections"),
      py::arg("threads"));
}

}  // namespace

PYBIND11_MODULE(_microtiles, m) {
  m.doc() = "Exact microtile decompositions (Kalojanov et al. 2012); see the package microtiles.";

  g_warning = PyErr_NewExceptionWithDoc("microtiles.MicrotilesWarning",
                                        "A warning of the library (dropped triangles, CORE, thread count).",
                                        PyExc_UserWarning, nullptr);
  m.attr("MicrotilesWarning") = py::handle(g_warning);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const py::builtin_exception&) {
      throw;
    } catch (const py::error_already_set&) {
      throw;
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, single_line(e.what()).c_str());
    } catch (const OutputError& e) {
      PyErr_SetString(PyExc_OSError, single_line(e.what()).c_str());
    } catch (const Interrupted&) {
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    } catch (const std::filesystem::filesystem_error& e) {
      PyErr_SetString(PyExc_OSError,
                      single_line("cannot access " + e.path1().string() + ": " + e.code().message()).c_str());
    } catch (const std::bad_alloc&) {
      PyErr_SetString(PyExc_MemoryError, "out of memory");
    } catch (const std::system_error& e) {
      if (e.code() == std::errc::resource_unavailable_try_again)
        PyErr_SetString(
            PyExc_OSError,
            ("cannot start the worker threads (" + e.code().message() + "): try a smaller threads").c_str());
      else
        PyErr_SetString(PyExc_RuntimeError, single_line(std::string("internal: ") + e.what()).c_str());
    } catch (const std::exception& e) {
      PyErr_SetString(PyExc_RuntimeError, single_line(std::string("internal: ") + e.what()).c_str());
    }
  });

  bind_numbers(m);
  bind_scene(m);
  bind_value_types(m);
  bind_decomposition(m);
  bind_similarity(m);
}
