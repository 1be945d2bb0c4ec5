#include "io/fe_analysis.h"

#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "util/error.h"

namespace hc {
namespace {

using nlohmann::json;

[[noreturn]] void bad(const std::string& origin, const std::string& what) {
  throw Error(ErrorKind::BadInput, origin + ": " + what, {}, "see README, section \"FE decks\", for the schema");
}

double number(const json& j, const char* key, const std::string& origin) {
  if (!j.contains(key)) bad(origin, std::string("missing \"") + key + "\"");
  if (!j[key].is_number()) bad(origin, std::string("\"") + key + "\" must be a number");
  return j[key].get<double>();
}

Vec3 vec3(const json& j, const std::string& origin) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    bad(origin, "expected an array of three numbers");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

std::string name_of(const json& j, const std::string& origin) {
  if (!j.contains("surface") || !j["surface"].is_string()) bad(origin, "missing \"surface\" (a surface name)");
  return j["surface"].get<std::string>();
}

void only_keys(const json& j, std::initializer_list<const char*> keys, const std::string& origin) {
  if (!j.is_object()) bad(origin, "expected an object");
  const std::set<std::string> ok(keys.begin(), keys.end());
  for (const auto& [k, v] : j.items())
    if (!ok.count(k)) bad(origin, "unknown key \"" + k + "\"");
}

const json& array_of(const json& j, const char* key, const std::string& origin) {
  static const json empty = json::array();
  if (!j.contains(key)) return empty;
  if (!j[key].is_array()) bad(origin, std::string("\"") + key + "\" must be an array");
  return j[key];
}

}  // namespace

FeAnalysis parse_fe_analysis(const json& j, const std::string& origin) {
  only_keys(j, {"title", "material", "surfaces", "fixed", "pressure", "force", "output"}, origin);
  FeAnalysis a;
  if (j.contains("title")) {
    if (!j["title"].is_string()) bad(origin, "\"title\" must be a string");
    a.title = j["title"].get<std::string>();
  }
  if (!j.contains("material")) bad(origin, "missing \"material\" ({\"E\": ..., \"nu\": ...})");
  {
    const json& m = j["material"];
    const std::string o = origin + ": material";
    only_keys(m, {"name", "E", "nu", "density"}, o);
    if (m.contains("name")) {
      if (!m["name"].is_string()) bad(o, "\"name\" must be a string");
      a.material.name = m["name"].get<std::string>();
    }
    a.material.E = number(m, "E", o);
    a.material.nu = number(m, "nu", o);
    if (m.contains("density")) a.material.density = number(m, "density", o);
    if (!(a.material.E > 0)) bad(o, "E must be positive");
    if (!(a.material.nu > -1 && a.material.nu < 0.5)) bad(o, "nu must lie in (-1, 0.5)");
    if (a.material.density && !(*a.material.density > 0)) bad(o, "density must be positive");
  }
  if (j.contains("surfaces")) {
    const json& s = j["surfaces"];
    if (!s.is_object()) bad(origin, "\"surfaces\" must be an object {name: definition}");
    for (const auto& [name, d] : s.items()) {
      const std::string o = origin + ": surfaces." + name;
      only_keys(d, {"from", "box", "half_space", "normal", "normal_min_cos"}, o);
      FeSurfaceDef def;
      def.name = name;
      if (!d.contains("from")) bad(o, "missing \"from\" (names of patches or surfaces)");
      if (d["from"].is_string()) def.from.push_back(d["from"].get<std::string>());
      else if (d["from"].is_array())
        for (const auto& f : d["from"]) {
          if (!f.is_string()) bad(o, "\"from\" must hold names");
          def.from.push_back(f.get<std::string>());
        }
      else bad(o, "\"from\" must be a name or an array of names");
      if (d.contains("box")) {
        only_keys(d["box"], {"min", "max"}, o + ".box");
        if (!d["box"].contains("min") || !d["box"].contains("max")) bad(o, "\"box\" needs \"min\" and \"max\"");
        def.box = std::array<Vec3, 2>{vec3(d["box"]["min"], o + ".box.min"), vec3(d["box"]["max"], o + ".box.max")};
      }
      if (d.contains("half_space")) {
        only_keys(d["half_space"], {"point", "normal"}, o + ".half_space");
        if (!d["half_space"].contains("point") || !d["half_space"].contains("normal"))
          bad(o, "\"half_space\" needs \"point\" and \"normal\"");
        def.half_space = std::array<Vec3, 2>{vec3(d["half_space"]["point"], o + ".half_space.point"),
                                             vec3(d["half_space"]["normal"], o + ".half_space.normal")};
      }
      if (d.contains("normal")) def.normal = vec3(d["normal"], o + ".normal");
      if (d.contains("normal_min_cos")) def.normal_min_cos = number(d, "normal_min_cos", o);
      a.surfaces.push_back(std::move(def));
    }
  }
  const json& fixed = array_of(j, "fixed", origin);
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    const std::string o = origin + ": fixed[" + std::to_string(i) + "]";
    only_keys(fixed[i], {"surface", "dofs", "value"}, o);
    FeFixed f;
    f.surface = name_of(fixed[i], o);
    if (fixed[i].contains("dofs")) {
      const json& d = fixed[i]["dofs"];
      if (d.is_string() && d.get<std::string>() == "all") f.dofs = {1, 2, 3};
      else if (d.is_array()) {
        f.dofs.clear();
        for (const auto& x : d) {
          if (!x.is_number_integer() || x.get<int>() < 1 || x.get<int>() > 3) bad(o, "\"dofs\" holds 1, 2 or 3");
          f.dofs.push_back(x.get<int>());
        }
        if (f.dofs.empty()) bad(o, "\"dofs\" is empty");
      } else bad(o, "\"dofs\" must be \"all\" or an array of 1, 2, 3");
    }
    if (fixed[i].contains("value")) f.value = number(fixed[i], "value", o);
    a.fixed.push_back(std::move(f));
  }
  const json& pressure = array_of(j, "pressure", origin);
  for (std::size_t i = 0; i < pressure.size(); ++i) {
    const std::string o = origin + ": pressure[" + std::to_string(i) + "]";
    only_keys(pressure[i], {"surface", "value"}, o);
    a.pressure.push_back({name_of(pressure[i], o), number(pressure[i], "value", o)});
  }
  const json& force = array_of(j, "force", origin);
  for (std::size_t i = 0; i < force.size(); ++i) {
    const std::string o = origin + ": force[" + std::to_string(i) + "]";
    only_keys(force[i], {"surface", "total"}, o);
    if (!force[i].contains("total")) bad(o, "missing \"total\" ([Fx, Fy, Fz])");
    a.force.push_back({name_of(force[i], o), vec3(force[i]["total"], o + ".total")});
  }
  if (a.fixed.empty()) bad(origin, "no \"fixed\" support: the static problem would be singular");
  if (a.pressure.empty() && a.force.empty()) bad(origin, "no load: give \"pressure\" or \"force\"");
  if (j.contains("output")) {
    const json& o = j["output"];
    only_keys(o, {"frd", "print_u", "print_s", "print_reactions"}, origin + ": output");
    auto flag = [&](const char* k, bool& v) {
      if (!o.contains(k)) return;
      if (!o[k].is_boolean()) bad(origin + ": output", std::string("\"") + k + "\" must be true or false");
      v = o[k].get<bool>();
    };
    flag("frd", a.frd);
    if (o.contains("print_u")) {
      const json& pu = o["print_u"];
      if (pu.is_boolean()) {
        if (pu.get<bool>()) a.print_u = {"NALL"};
      } else if (pu.is_array()) {
        for (const auto& x : pu) {
          if (!x.is_string()) bad(origin + ": output", "\"print_u\" holds surface names");
          a.print_u.push_back(x.get<std::string>());
        }
      } else bad(origin + ": output", "\"print_u\" must be true, false or an array of surface names");
    }
    flag("print_s", a.print_s);
    flag("print_reactions", a.print_reactions);
  }
  return a;
}

FeAnalysis read_fe_analysis(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) throw Error(ErrorKind::BadInput, "cannot open analysis file " + p.string());
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw Error(ErrorKind::BadInput, p.string() + ": not valid JSON: " + e.what());
  }
  return parse_fe_analysis(j, p.string());
}

}  // namespace hc
