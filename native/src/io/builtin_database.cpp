#include "brdfmix/io/builtin_database.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/brdf/diffuse.h"
#include "brdfmix/brdf/layered.h"
#include "brdfmix/brdf/microfacet.h"
#include "brdfmix/brdf/sheen.h"
#include "brdfmix/io/tabulate.h"

namespace brdfmix {

BuiltinMaterial::BuiltinMaterial(std::string name, std::string category, Builder build)
    : name_(std::move(name)), category_(std::move(category)), build_(std::move(build)) {
  if (!build_) throw InvalidArgument("builtin material '" + name_ + "' has no model builder");
}

const BrdfEvaluator& BuiltinMaterial::evaluator() const {
  std::call_once(once_, [this] { model_ = build_(); });
  return *model_;
}

TabularBrdf BuiltinMaterial::table() const { return tabulate(evaluator()); }

SlicePlane BuiltinMaterial::slice_plane() const { return tabulate_plane(evaluator()); }

std::vector<std::string> builtin_categories() {
  return {"metal", "paint", "metallic-paint", "plastic", "phenolic", "fabric", "rubber", "wood", "stone"};
}

namespace {

// Blender's convention: GGX alpha = roughness^2.
double alpha_of(double roughness) { return roughness * roughness; }

// Complex refractive indices (n + i k) at R = 650 nm, G = 550 nm, B = 450 nm.
struct Ior {
  Rgb n, k;
};
// Values from refractiveindex.info as tabulated at 650/550/450 nm by Chaos Group, "Understanding
// metalness" (V-Ray blog): Au, Ag, Cu (Johnson & Christy 1972), Al (Rakic 1995), Cr, Fe (Johnson &
// Christy 1974), Pt, Pb.
const Ior kGold{{0.18299, 0.42108, 1.3734}, {3.4242, 2.3459, 1.7704}};
const Ior kSilver{{0.15943, 0.14512, 0.13547}, {3.9291, 3.1900, 2.3808}};
const Ior kCopper{{0.27105, 0.67693, 1.3164}, {3.6092, 2.6248, 2.2921}};
const Ior kAluminium{{1.3456, 0.96521, 0.61722}, {7.4746, 6.3995, 5.3031}};
const Ior kChrome{{3.1071, 3.1812, 2.3230}, {3.3314, 3.3291, 3.1350}};
const Ior kIron{{2.9114, 2.9497, 2.5845}, {3.0893, 2.9318, 2.7670}};
const Ior kPlatinum{{2.3757, 2.0847, 1.8453}, {4.2655, 3.7153, 3.1365}};
const Ior kLead{{1.91, 1.83, 1.44}, {3.51, 3.40, 3.18}};
// Approximate readings of Johnson & Christy 1974 (refractiveindex.info) at the three wavelengths;
// normal reflectance Ni ~ (0.66, 0.63, 0.57), Ti ~ (0.55, 0.58, 0.52).
const Ior kNickel{{2.01, 1.83, 1.61}, {3.84, 3.42, 2.93}};
const Ior kTitanium{{2.74, 2.54, 2.16}, {3.30, 3.43, 2.93}};
// Brass (Cu-Zn): approximate readings of Querry 1987 (refractiveindex.info "CuZn").
const Ior kBrass{{0.444, 0.527, 1.094}, {3.695, 2.765, 1.829}};
// Bronze (Cu-Sn) has no standard optical dataset: illustrative values chosen to give its typical
// normal reflectance ~ (0.79, 0.62, 0.44); not a measurement.
const Ior kBronze{{0.60, 0.95, 1.30}, {3.00, 2.50, 2.00}};

EvaluatorPtr metal(const Ior& ior, double roughness) {
  return std::make_shared<GgxConductorBrdf>(alpha_of(roughness), ior.n, ior.k);
}

EvaluatorPtr coat(double roughness, double eta) {
  return std::make_shared<GgxDielectricBrdf>(alpha_of(roughness), eta);
}

// Clear dielectric specular over a Lambertian body (paints, plastics, varnished wood, polished stone).
EvaluatorPtr coated_lambert(const Rgb& rho, double roughness, double eta) {
  return LayeredBrdf::over_lambert(coat(roughness, eta), rho);
}

// Dielectric specular over an Oren-Nayar body (rubbers, phenolics, matte wood and stone).
EvaluatorPtr coated_oren_nayar(const Rgb& rho, double sigma, double roughness, double eta) {
  return LayeredBrdf::over(coat(roughness, eta), std::make_shared<OrenNayarBrdf>(rho, sigma));
}

// Metallic paint: a smooth clear coat over metal flakes (tinted, rough) plus pigment.
EvaluatorPtr metallic_paint(const Ior& flake_ior, double flake_roughness, const Rgb& flake_tint, const Rgb& pigment,
                            double coat_roughness) {
  const Rgb pigment_weight{1 - flake_tint[0], 1 - flake_tint[1], 1 - flake_tint[2]};
  auto base = std::make_shared<SumBrdf>(std::vector<SumBrdf::Term>{
      {flake_tint, metal(flake_ior, flake_roughness)},
      {pigment_weight, std::make_shared<LambertBrdf>(pigment)},
  });
  return LayeredBrdf::over(coat(coat_roughness, 1.5), base);
}

// Fabric: Charlie sheen layered over Oren-Nayar fibres plus a retro-reflection lobe.
EvaluatorPtr fabric(const Rgb& rho, double sigma, const Rgb& sheen, double sheen_alpha, double retro_weight,
                    double retro_exponent) {
  const double w = 1 - retro_weight;
  auto base = std::make_shared<SumBrdf>(std::vector<SumBrdf::Term>{
      {{w, w, w}, std::make_shared<OrenNayarBrdf>(rho, sigma)},
      {{retro_weight, retro_weight, retro_weight}, std::make_shared<RetroReflectionBrdf>(rho, retro_exponent)},
  });
  return LayeredBrdf::over(std::make_shared<CharlieSheenBrdf>(sheen, sheen_alpha), base);
}

struct Entry {
  std::string name, category;
  BuiltinMaterial::Builder build;
};

std::vector<Entry> catalogue() {
  std::vector<Entry> e;
  auto add = [&e](std::string name, const char* category, BuiltinMaterial::Builder b) {
    e.push_back({std::move(name), category, std::move(b)});
  };
  // --- metals: GGX conductor with the complex index per channel ---
  struct M {
    const char* stem;
    const Ior* ior;
  };
  for (const M& m : {M{"gold", &kGold}, M{"silver", &kSilver}, M{"copper", &kCopper}, M{"aluminium", &kAluminium}}) {
    const Ior ior = *m.ior;
    add((std::string(m.stem) + "-polished"), "metal", [ior] { return metal(ior, 0.12); });
    add((std::string(m.stem) + "-satin"), "metal", [ior] { return metal(ior, 0.30); });
    add((std::string(m.stem) + "-rough"), "metal", [ior] { return metal(ior, 0.50); });
  }
  add("chrome-polished", "metal", [] { return metal(kChrome, 0.08); });
  add("chrome-satin", "metal", [] { return metal(kChrome, 0.25); });
  add("iron-polished", "metal", [] { return metal(kIron, 0.15); });
  add("iron-rough", "metal", [] { return metal(kIron, 0.45); });
  add("nickel-polished", "metal", [] { return metal(kNickel, 0.12); });
  add("nickel-satin", "metal", [] { return metal(kNickel, 0.30); });
  add("titanium-satin", "metal", [] { return metal(kTitanium, 0.30); });
  add("titanium-rough", "metal", [] { return metal(kTitanium, 0.50); });
  add("brass-polished", "metal", [] { return metal(kBrass, 0.12); });
  add("brass-satin", "metal", [] { return metal(kBrass, 0.30); });
  add("bronze-satin", "metal", [] { return metal(kBronze, 0.30); });
  add("bronze-rough", "metal", [] { return metal(kBronze, 0.50); });
  add("platinum-polished", "metal", [] { return metal(kPlatinum, 0.12); });
  add("lead-rough", "metal", [] { return metal(kLead, 0.50); });

  // --- paints: clear dielectric specular (eta 1.5) over a diffuse pigment ---
  add("white-acrylic-paint", "paint", [] { return coated_lambert({0.80, 0.80, 0.78}, 0.35, 1.5); });
  add("red-acrylic-paint", "paint", [] { return coated_lambert({0.55, 0.06, 0.05}, 0.35, 1.5); });
  add("blue-acrylic-paint", "paint", [] { return coated_lambert({0.05, 0.12, 0.50}, 0.35, 1.5); });
  add("green-latex-paint", "paint", [] { return coated_lambert({0.10, 0.40, 0.12}, 0.50, 1.5); });
  add("yellow-enamel-paint", "paint", [] { return coated_lambert({0.75, 0.60, 0.06}, 0.20, 1.5); });
  add("orange-paint-matte", "paint", [] { return coated_lambert({0.80, 0.30, 0.04}, 0.65, 1.5); });
  add("pink-paint-satin", "paint", [] { return coated_lambert({0.80, 0.45, 0.50}, 0.40, 1.5); });
  add("black-paint-gloss", "paint", [] { return coated_lambert({0.02, 0.02, 0.02}, 0.10, 1.5); });
  add("gray-primer-matte", "paint", [] { return coated_oren_nayar({0.35, 0.35, 0.35}, 0.5, 0.70, 1.5); });

  // --- metallic paints: smooth clear coat over aluminium (or gold) flakes and pigment ---
  add("silver-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kAluminium, 0.45, {0.60, 0.60, 0.60}, {0.50, 0.50, 0.50}, 0.06); });
  add("blue-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kAluminium, 0.45, {0.15, 0.25, 0.60}, {0.02, 0.05, 0.35}, 0.06); });
  add("red-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kAluminium, 0.45, {0.60, 0.08, 0.06}, {0.40, 0.02, 0.02}, 0.06); });
  add("green-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kAluminium, 0.40, {0.10, 0.50, 0.20}, {0.02, 0.20, 0.05}, 0.08); });
  add("gold-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kGold, 0.40, {0.60, 0.60, 0.60}, {0.40, 0.25, 0.05}, 0.06); });
  add("black-metallic-paint", "metallic-paint",
      [] { return metallic_paint(kAluminium, 0.50, {0.12, 0.12, 0.14}, {0.01, 0.01, 0.01}, 0.05); });

  // --- plastics: dielectric surface (PMMA 1.49, ABS 1.54, PC 1.59) over a diffuse body ---
  add("red-plastic-glossy", "plastic", [] { return coated_lambert({0.60, 0.05, 0.04}, 0.10, 1.49); });
  add("blue-plastic-glossy", "plastic", [] { return coated_lambert({0.04, 0.10, 0.55}, 0.10, 1.54); });
  add("white-plastic-glossy", "plastic", [] { return coated_lambert({0.85, 0.85, 0.83}, 0.12, 1.54); });
  add("black-plastic-glossy", "plastic", [] { return coated_lambert({0.015, 0.015, 0.015}, 0.08, 1.59); });
  add("yellow-plastic-matte", "plastic", [] { return coated_lambert({0.80, 0.65, 0.05}, 0.55, 1.54); });
  add("green-plastic-satin", "plastic", [] { return coated_lambert({0.08, 0.45, 0.12}, 0.30, 1.49); });
  add("gray-plastic-rough", "plastic", [] { return coated_lambert({0.30, 0.30, 0.30}, 0.70, 1.50); });
  add("violet-plastic-satin", "plastic", [] { return coated_lambert({0.30, 0.10, 0.45}, 0.30, 1.54); });

  // --- phenolics: hard glossy resin (eta 1.6) over a slightly rough body ---
  add("red-phenolic", "phenolic", [] { return coated_oren_nayar({0.45, 0.05, 0.04}, 0.3, 0.15, 1.6); });
  add("black-phenolic", "phenolic", [] { return coated_oren_nayar({0.02, 0.02, 0.02}, 0.3, 0.12, 1.6); });
  add("yellow-phenolic", "phenolic", [] { return coated_oren_nayar({0.70, 0.50, 0.08}, 0.3, 0.20, 1.6); });
  add("brown-phenolic", "phenolic", [] { return coated_oren_nayar({0.25, 0.12, 0.05}, 0.3, 0.25, 1.6); });

  // --- fabrics: sheen over Oren-Nayar fibres with retro-reflection ---
  add("red-fabric-velvet", "fabric", [] { return fabric({0.50, 0.04, 0.06}, 0.5, {0.60, 0.15, 0.15}, 0.30, 0.30, 8); });
  add("black-fabric-velvet", "fabric",
      [] { return fabric({0.02, 0.02, 0.02}, 0.5, {0.25, 0.25, 0.25}, 0.35, 0.30, 8); });
  add("blue-fabric-cotton", "fabric",
      [] { return fabric({0.08, 0.15, 0.45}, 0.6, {0.15, 0.15, 0.15}, 0.60, 0.15, 4); });
  add("white-fabric-felt", "fabric", [] { return fabric({0.75, 0.75, 0.75}, 0.8, {0.20, 0.20, 0.20}, 0.70, 0.20, 3); });
  add("green-fabric-wool", "fabric", [] { return fabric({0.10, 0.30, 0.08}, 0.7, {0.20, 0.30, 0.15}, 0.50, 0.20, 5); });
  add("beige-fabric-linen", "fabric",
      [] { return fabric({0.55, 0.45, 0.30}, 0.5, {0.25, 0.25, 0.25}, 0.45, 0.10, 6); });
  add("pink-fabric-satin", "fabric",
      [] { return fabric({0.70, 0.35, 0.45}, 0.3, {0.70, 0.50, 0.55}, 0.20, 0.05, 10); });

  // --- rubbers: rough dielectric (eta 1.52) over a rough body ---
  add("black-rubber", "rubber", [] { return coated_oren_nayar({0.02, 0.02, 0.02}, 0.3, 0.45, 1.52); });
  add("gray-rubber", "rubber", [] { return coated_oren_nayar({0.18, 0.18, 0.18}, 0.3, 0.50, 1.52); });
  add("red-rubber", "rubber", [] { return coated_oren_nayar({0.40, 0.05, 0.04}, 0.3, 0.45, 1.52); });
  add("blue-rubber", "rubber", [] { return coated_oren_nayar({0.04, 0.08, 0.30}, 0.3, 0.50, 1.52); });

  // --- woods: varnish / oil / raw ---
  add("cherry-wood-varnished", "wood", [] { return coated_lambert({0.38, 0.13, 0.06}, 0.12, 1.5); });
  add("maple-wood-varnished", "wood", [] { return coated_lambert({0.62, 0.42, 0.22}, 0.15, 1.5); });
  add("walnut-wood-oiled", "wood", [] { return coated_lambert({0.18, 0.09, 0.04}, 0.35, 1.5); });
  add("oak-wood-matte", "wood", [] { return coated_oren_nayar({0.50, 0.34, 0.18}, 0.4, 0.60, 1.5); });
  add("pine-wood-raw", "wood", [] { return coated_oren_nayar({0.65, 0.48, 0.28}, 0.5, 0.75, 1.5); });
  add("dark-wood-lacquered", "wood", [] { return coated_lambert({0.09, 0.045, 0.025}, 0.06, 1.5); });

  // --- stones and minerals (calcite 1.49-1.66, quartz/feldspar ~1.55, obsidian 1.49, jade 1.65) ---
  add("white-marble-polished", "stone", [] { return coated_lambert({0.82, 0.80, 0.76}, 0.08, 1.49); });
  add("gray-granite-polished", "stone", [] { return coated_lambert({0.30, 0.29, 0.28}, 0.15, 1.55); });
  add("dark-slate-honed", "stone", [] { return coated_oren_nayar({0.09, 0.10, 0.11}, 0.4, 0.45, 1.55); });
  add("sandstone-rough", "stone", [] { return coated_oren_nayar({0.55, 0.42, 0.30}, 0.8, 0.80, 1.54); });
  add("black-obsidian-polished", "stone", [] { return coated_lambert({0.01, 0.01, 0.012}, 0.05, 1.49); });
  add("green-jade-polished", "stone", [] { return coated_lambert({0.18, 0.38, 0.20}, 0.10, 1.65); });
  add("pink-jasper-polished", "stone", [] { return coated_lambert({0.55, 0.30, 0.28}, 0.12, 1.54); });
  add("white-limestone-rough", "stone", [] { return coated_oren_nayar({0.70, 0.68, 0.60}, 0.9, 0.85, 1.6); });
  return e;
}

// --- builtin:N ---------------------------------------------------------------------------------
// Counter-based randomness: value j of material i is splitmix64(i, j) mapped to [0, 1), so every
// material's parameters depend only on its index (no shared generator state).
double unit(std::uint64_t i, std::uint64_t j) {
  std::uint64_t z = i * 0x9E3779B97F4A7C15ull + (j + 1) * 0xD1B54A32D192ED03ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return double(z >> 11) * (1.0 / 9007199254740992.0);
}
double between(double a, double b, double u) { return a + (b - a) * u; }

// A pigment albedo: hue, saturation and value drawn per material; the name is the nearest colour word.
struct Pigment {
  Rgb rho;
  std::string word;
};
Pigment pigment(std::uint64_t i, std::uint64_t j, double max_value) {
  const double h = unit(i, j) * 6.0, sat = unit(i, j + 1), val = between(0.02, max_value, unit(i, j + 2));
  const double c = val * sat, x = c * (1 - std::fabs(std::fmod(h, 2.0) - 1)), m = val - c;
  const int sector = int(h) % 6;
  const Rgb base = sector == 0   ? Rgb{c, x, 0}
                   : sector == 1 ? Rgb{x, c, 0}
                   : sector == 2 ? Rgb{0, c, x}
                   : sector == 3 ? Rgb{0, x, c}
                   : sector == 4 ? Rgb{x, 0, c}
                                 : Rgb{c, 0, x};
  const Rgb rho{base[0] + m, base[1] + m, base[2] + m};
  std::string word;
  if (val < 0.08)
    word = "black";
  else if (sat < 0.18)
    word = val > 0.6 ? "white" : "gray";
  else {
    static const char* const hues[] = {"red",  "orange", "yellow", "lime",   "green",   "teal",
                                       "cyan", "azure",  "blue",   "violet", "magenta", "pink"};
    word = hues[int(h * 2.0) % 12];
    if (val < 0.25) word = "dark-" + word;
  }
  return {rho, word};
}

std::string finish(double roughness) {
  return roughness < 0.12   ? "polished"
         : roughness < 0.25 ? "glossy"
         : roughness < 0.45 ? "satin"
         : roughness < 0.65 ? "matte"
                            : "rough";
}

std::string numbered(const std::string& stem, int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "-%04d", i);
  return stem + buf;
}

Entry random_entry(int index) {
  const auto i = std::uint64_t(index);
  struct Named {
    const char* name;
    const Ior* ior;
  };
  static const Named metals[] = {{"gold", &kGold},           {"silver", &kSilver}, {"copper", &kCopper},
                                 {"aluminium", &kAluminium}, {"chrome", &kChrome}, {"iron", &kIron},
                                 {"platinum", &kPlatinum},   {"lead", &kLead},     {"nickel", &kNickel},
                                 {"titanium", &kTitanium},   {"brass", &kBrass},   {"bronze", &kBronze}};
  const auto pick_metal = [&](std::uint64_t j) { return metals[int(unit(i, j) * 12) % 12]; };
  const double r = between(0.05, 0.8, unit(i, 0));  // surface roughness (GGX alpha = r^2)
  const double eta = between(1.45, 1.65, unit(i, 1));
  switch (index % 9) {
    case 0: {
      const Named m = pick_metal(2);
      const Ior ior = *m.ior;
      return {numbered(std::string(m.name) + "-metal-" + finish(r), index), "metal",
              [ior, r] { return metal(ior, r); }};
    }
    case 1: {
      const Pigment p = pigment(i, 3, 0.85);
      const double rc = between(0.08, 0.7, unit(i, 0));
      return {numbered(p.word + "-paint-" + finish(rc), index), "paint",
              [p, rc, eta] { return coated_lambert(p.rho, rc, eta); }};
    }
    case 2: {
      const Named m = pick_metal(2);
      const Pigment p = pigment(i, 3, 0.6);
      const double tint = between(0.1, 0.7, unit(i, 6)), flake_r = between(0.3, 0.6, unit(i, 7));
      const double coat_r = between(0.04, 0.15, unit(i, 0));
      const Ior ior = *m.ior;
      Rgb flake{tint * (0.3 + 0.7 * p.rho[0]), tint * (0.3 + 0.7 * p.rho[1]), tint * (0.3 + 0.7 * p.rho[2])};
      return {numbered(p.word + "-" + m.name + "-metallic-paint", index), "metallic-paint",
              [ior, flake_r, flake, p, coat_r] { return metallic_paint(ior, flake_r, flake, p.rho, coat_r); }};
    }
    case 3: {
      const Pigment p = pigment(i, 3, 0.85);
      return {numbered(p.word + "-plastic-" + finish(r), index), "plastic",
              [p, r, eta] { return coated_lambert(p.rho, r, eta); }};
    }
    case 4: {
      const Pigment p = pigment(i, 3, 0.7);
      const double rc = between(0.08, 0.3, unit(i, 0));
      return {numbered(p.word + "-phenolic-" + finish(rc), index), "phenolic",
              [p, rc] { return coated_oren_nayar(p.rho, 0.3, rc, 1.6); }};
    }
    case 5: {
      const Pigment p = pigment(i, 3, 0.8);
      const double sigma = between(0.3, 0.9, unit(i, 6)), sheen = between(0.1, 0.6, unit(i, 7));
      const double sheen_alpha = between(0.2, 0.7, unit(i, 8)), retro = between(0.05, 0.3, unit(i, 9));
      const double exponent = between(3, 10, unit(i, 10));
      const Rgb sh{sheen * (0.5 + 0.5 * p.rho[0]), sheen * (0.5 + 0.5 * p.rho[1]), sheen * (0.5 + 0.5 * p.rho[2])};
      const char* weave = sheen_alpha < 0.35 ? "velvet" : sheen_alpha < 0.5 ? "satin" : "cotton";
      return {numbered(p.word + "-fabric-" + weave, index), "fabric", [p, sigma, sh, sheen_alpha, retro, exponent] {
                return fabric(p.rho, sigma, sh, sheen_alpha, retro, exponent);
              }};
    }
    case 6: {
      const Pigment p = pigment(i, 3, 0.45);
      const double rc = between(0.35, 0.7, unit(i, 0));
      return {numbered(p.word + "-rubber-" + finish(rc), index), "rubber",
              [p, rc] { return coated_oren_nayar(p.rho, 0.3, rc, 1.52); }};
    }
    case 7: {
      // Wood: browns (hue 15-40 degrees), varnished (smooth coat) or raw (rough Oren-Nayar).
      const double v = between(0.08, 0.65, unit(i, 3)), s2 = between(0.45, 0.8, unit(i, 4));
      const Rgb rho{v, v * (1 - s2 * 0.55), v * (1 - s2 * 0.85)};
      const bool varnished = unit(i, 5) < 0.5;
      const double rc = varnished ? between(0.05, 0.3, unit(i, 0)) : between(0.5, 0.85, unit(i, 0));
      const std::string tone = v < 0.2 ? "dark" : v < 0.4 ? "brown" : "light";
      if (varnished)
        return {numbered(tone + "-wood-varnished-" + finish(rc), index), "wood",
                [rho, rc] { return coated_lambert(rho, rc, 1.5); }};
      return {numbered(tone + "-wood-raw-" + finish(rc), index), "wood",
              [rho, rc] { return coated_oren_nayar(rho, 0.5, rc, 1.5); }};
    }
    default: {
      const Pigment p = pigment(i, 3, 0.8);
      const bool polished = unit(i, 11) < 0.5;
      const double rc = polished ? between(0.04, 0.2, unit(i, 0)) : between(0.4, 0.85, unit(i, 0));
      if (polished)
        return {numbered(p.word + "-stone-" + finish(rc), index), "stone",
                [p, rc, eta] { return coated_lambert(p.rho, rc, eta); }};
      return {numbered(p.word + "-stone-" + finish(rc), index), "stone",
              [p, rc, eta] { return coated_oren_nayar(p.rho, 0.7, rc, eta); }};
    }
  }
}

}  // namespace

std::vector<MaterialPtr> builtin_random_materials(int n) {
  if (n < 1 || n > 100000)
    throw InvalidArgument("builtin:N needs 1 <= N <= 100000 materials, got " + std::to_string(n));
  std::vector<MaterialPtr> out;
  out.reserve(std::size_t(n));
  for (int i = 0; i < n; ++i) {
    Entry e = random_entry(i);
    out.push_back(std::make_shared<BuiltinMaterial>(e.name, e.category, std::move(e.build)));
  }
  return out;
}

std::vector<MaterialPtr> builtin_materials() {
  std::vector<MaterialPtr> out;
  for (Entry& entry : catalogue())
    out.push_back(std::make_shared<BuiltinMaterial>(entry.name, entry.category, std::move(entry.build)));
  return out;
}

}  // namespace brdfmix
