// hexconform convert IN -o OUT: the paper's conversion of a (non-conformal) hex-dominant mesh of
// hexes, prisms, tets and pyramids into a conformal mesh of hexes, prisms and tets only.
// Exit 0 ok, 2 bad input (the message names the section-4 rule and the element ids), 1 if the
// result would fail check_mesh (nothing is written then), 3 internal error.
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "convert/convert_mesh.h"
#include "convert/convert_report.h"
#include "io/mesh_io.h"
#include "util/atomic_file.h"
#include "util/error.h"
#include "check/check_mesh.h"

namespace {

struct ConvertArgs {
  std::string in, out, report;
  bool no_smooth = false, no_caps = false, no_centre = false, no_legalise = false, quiet = false;
  int threads = 0;
  std::size_t max_elements = 0;
};

// Every template makes at least 8 elements of a cell (tets 8 or 16, prisms 8 or more, hexes 8 in
// H0 and more in H1..H9); a pyramid is first split into 2 tets. So this is a lower bound of the
// output: a refusal is never wrong, and it costs only the read.
std::size_t min_converted_elements(const hc::Mesh& m) {
  std::size_t n = 0;
  for (const auto& b : m.blocks) n += b.size() * (hc::linear_type(b.type) == hc::ElemType::Pyramid5 ? 16 : 8);
  return n;
}

hc::cli::Command register_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* sub = app.add_subcommand(
      "convert", "Convert a non-conformal hex-dominant volume mesh into a conformal one without pyramids");
  sub->add_option("IN", args->in, "input volume mesh (.msh .vtu .vtk .inp .mesh)")->required()->check(CLI::ExistingFile);
  sub->add_option("-o,--output", args->out, "output mesh; the format follows the extension")->required();
  sub->add_option("--report", args->report, "write the conversion statistics as JSON here");
  sub->add_flag("--no-smooth", args->no_smooth, "leave interior nodes where the templates put them");
  sub->add_flag("--no-cap-suppression", args->no_caps, "keep facing cap modules (section 5)");
  sub->add_flag("--no-centre-removal", args->no_centre, "keep every tet centre node (16 tets per tet)");
  sub->add_flag("--no-legalise", args->no_legalise,
                "refuse section-4 violations instead of splitting the offending elements into tets");
  sub->add_option("--threads", args->threads, "worker threads, 0 = all cores")->check(CLI::NonNegativeNumber);
  sub->add_option("--max-elements", args->max_elements,
                  "refuse, before converting, an input whose output would have more elements (8 per input element at least)");
  sub->add_flag("-q,--quiet", args->quiet, "no progress or statistics on stdout");
  return {sub, [args]() {
            const hc::Mesh in = hc::read_mesh(args->in);
            if (args->max_elements > 0 && min_converted_elements(in) > args->max_elements)
              throw hc::Error(hc::ErrorKind::BadInput,
                              fmt::format("the conversion of {} elements makes at least {}, more than --max-elements {}",
                                          in.num_elements(), min_converted_elements(in), args->max_elements),
                              hc::Location{args->in}, "coarsen the input or raise --max-elements");
            hc::ConvertOptions opt;
            opt.smooth = !args->no_smooth;
            opt.suppress_caps = !args->no_caps;
            opt.remove_centre_nodes = !args->no_centre;
            opt.legalise = !args->no_legalise;
            opt.threads = args->threads;
            opt.verify = false;  // checked here, so that the verdict also goes into the report
            if (!args->quiet)
              opt.progress = [](const std::string& stage, double f) {
                std::cerr << fmt::format("convert: {:<13} {:3.0f}%\n", stage, 100 * f);
              };
            hc::ConvertReport rep;
            hc::Mesh out;
            try {
              out = hc::convert_mesh(in, opt, &rep);
            } catch (const hc::Error& e) {
              // The input rules name elements, not the file: name it too.
              if (e.kind() != hc::ErrorKind::BadInput || !e.where().file.empty()) throw;
              hc::Location w = e.where();
              w.file = args->in;
              throw hc::Error(e.kind(), e.problem(), w, e.hint());
            }
            nlohmann::json j = rep.to_json();
            j["input_file"] = args->in;
            j["output_file"] = args->out;
            const hc::CheckReport chk = hc::check_mesh(out);
            j["check"] = hc::check_to_json(chk);
            if (!chk.passed()) {
              std::cerr << "hexconform convert: the result fails check (nothing written):\n"
                        << hc::format_check_report(chk) << "\n";
              if (!args->report.empty())
                hc::write_atomically(args->report, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
              return 1;
            }
            hc::write_mesh(args->out, out);
            if (!args->report.empty())
              hc::write_atomically(args->report, [&](std::ostream& os) { os << j.dump(2) << "\n"; });
            if (!args->quiet) {
              std::cout << args->in << " -> " << args->out << "\n";
              rep.print(std::cout);
            }
            return 0;
          }};
}

const bool registered = hc::cli::add(&register_convert);

}  // namespace
