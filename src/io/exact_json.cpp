#include "io/exact_json.hpp"

#include "microtiles/export.hpp"

namespace microtiles {

namespace exact_json {

ojson vec(const Vec3& v) { return ojson::array({to_string(v.x), to_string(v.y), to_string(v.z)}); }

namespace {
ojson chart(const ExactChart& c) {
  ojson o;
  o["o"] = vec(c.o);
  o["ea"] = vec(c.ea);
  o["eb"] = vec(c.eb);
  return o;
}
}  // namespace

ojson arc(const ExactArc& a) {
  ojson o;
  ojson conic = ojson::array();
  for (const Rational& c : a.conic) conic.push_back(to_string(c));
  o["conic"] = std::move(conic);
  if (a.line) {
    ojson l;
    l["a"] = to_string(a.line->a);
    l["b"] = to_string(a.line->b);
    l["c"] = to_string(a.line->c);
    l["sqrt"] = to_string(a.line->root);
    l["sign"] = a.line->sign;
    o["line"] = std::move(l);
  }
  o["orientation"] = a.orientation;
  o["source"] = a.source;
  o["target"] = a.target;
  return o;
}

ojson border(const ExactBorder& b) {
  ojson o;
  if (b.on_line) {
    ojson l;
    l["p"] = vec(b.p);
    l["d"] = vec(b.d);
    o["line"] = std::move(l);
    o["t"] = b.t;
    return o;
  }
  o["chart"] = chart(b.chart);
  o["arcs"] = ojson::array();
  for (const ExactArc& a : b.arcs) o["arcs"].push_back(arc(a));
  return o;
}

ojson borders(const std::vector<ExactBorder>& bs) {
  ojson out = ojson::array();
  for (const ExactBorder& b : bs) out.push_back(border(b));
  return out;
}

ojson piece(const ExactPiece& p) {
  ojson o;
  o["instance"] = p.instance;
  o["plane"] = p.plane;
  o["chart"] = chart(p.chart);
  ojson loops = ojson::array();
  for (const ExactLoop& l : p.loops) {
    ojson lo;
    lo["outer"] = l.outer;
    lo["arcs"] = ojson::array();
    for (const ExactArc& a : l.arcs) lo["arcs"].push_back(arc(a));
    loops.push_back(std::move(lo));
  }
  o["loops"] = std::move(loops);
  return o;
}

}  // namespace exact_json

std::string boundaries_json(const Decomposition& d) {
  exact_json::ojson j;
  j["format"] = "microtiles-boundaries/1";
  j["pieces"] = exact_json::ojson::array();
  for (const ExactPiece& p : d.boundaries) j["pieces"].push_back(exact_json::piece(p));
  return j.dump();
}

}  // namespace microtiles
