#include "colour_map.h"

#include <algorithm>
#include <cmath>

namespace hc {

Rgb type_colour(ElemType t) {
  switch (linear_type(t)) {
    case ElemType::Hex8: return {70, 130, 225};
    case ElemType::Prism6: return {245, 160, 40};
    case ElemType::Tet4: return {70, 190, 70};
    case ElemType::Pyramid5: return {210, 70, 200};
    default: return {200, 200, 200};
  }
}

Rgb quality_colour(double sj) {
  if (!(sj > 0)) return kInvertedColour;
  struct Stop {
    double t;
    Rgb c;
  };
  // Hot colours for the poor elements a reader must find, calm ones for good elements.
  static constexpr Stop kStops[] = {{0.0, {170, 0, 25}},   {0.25, {235, 60, 35}},  {0.5, {250, 205, 55}},
                                    {0.7, {165, 215, 95}}, {0.85, {70, 185, 165}}, {1.0, {45, 110, 190}}};
  const double t = std::min(sj, 1.0);
  for (std::size_t i = 1; i < std::size(kStops); ++i)
    if (t <= kStops[i].t) {
      const double a = (t - kStops[i - 1].t) / (kStops[i].t - kStops[i - 1].t);
      Rgb c;
      for (int k = 0; k < 3; ++k)
        c[k] = static_cast<std::uint8_t>(std::lround(kStops[i - 1].c[k] + a * (kStops[i].c[k] - kStops[i - 1].c[k])));
      return c;
    }
  return kStops[std::size(kStops) - 1].c;
}

}  // namespace hc
