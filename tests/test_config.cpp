// Config parsing and validation (engine/src/config.cpp): every error path has a test that matches
// its message (the key, the value and the allowed range), the defaults are the table of model.md
// section 6, relative defaults follow the fields they are relative to, --set wins over the file,
// and to_toml() parses back to the same Config.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "swell/engine/config.hpp"
#include "swell/engine/simulation.hpp"
#include "swell/engine/stability.hpp"

namespace {

using swell::Config;
using swell::ConfigError;
using swell::parse_config;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

// The message of the ConfigError that parsing throws, or a marker that no error was thrown (which
// no matcher below accepts).
std::string error_of(const std::string& toml, const std::vector<std::string>& overrides = {}) {
  try {
    parse_config(toml, overrides, "test.toml");
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("<wrong exception type: ") + e.what() + ">";
  }
  return "<no error thrown>";
}

// Three particles per side at the default spacing (box_length/n_per_side = 0.025/12), so that
// the default radius and target still fit; used where a test needs a small, valid base.
const std::vector<std::string> kSmallLattice = {"system.n_per_side=3", "system.box_length=0.00625"};

std::vector<std::string> with(std::vector<std::string> base, const std::vector<std::string>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

// ---------------------------------------------------------------------------------------------
// Defaults (model.md section 6).

TEST(ConfigDefaults, EqualTheTableOfModelSection6) {
  const Config c = parse_config("", {});
  EXPECT_EQ(c.system.n_per_side, 12);
  EXPECT_EQ(c.particle_count(), 1728);
  EXPECT_EQ(c.system.box_length, 0.025);
  EXPECT_EQ(c.system.radius, 5e-4);
  EXPECT_EQ(c.system.density, 2000.0);
  EXPECT_EQ(c.growth.rate, 0.02);
  EXPECT_EQ(c.growth.target_volume_fraction, 0.75);
  const double k = 100.0, gamma_n = 2e-4;
  EXPECT_EQ(c.contact.normal.k2_hat, k);
  EXPECT_DOUBLE_EQ(c.contact.normal.k1, 0.2 * k);
  EXPECT_DOUBLE_EQ(c.contact.normal.kc, 1.0 * k);
  EXPECT_EQ(c.contact.normal.phi_f, 0.05);
  EXPECT_EQ(c.contact.normal.gamma, gamma_n);
  for (const auto* mode : {&c.contact.sliding, &c.contact.rolling, &c.contact.torsion}) {
    EXPECT_DOUBLE_EQ(mode->k, 0.2 * k);
    EXPECT_DOUBLE_EQ(mode->gamma, 0.25 * gamma_n);
  }
  EXPECT_EQ(c.contact.sliding.mu_static, 1.0);
  EXPECT_EQ(c.contact.sliding.mu_dynamic, 1.0);
  EXPECT_EQ(c.contact.rolling.mu_static, 0.1);
  EXPECT_EQ(c.contact.rolling.mu_dynamic, 0.1);
  EXPECT_EQ(c.contact.torsion.mu_static, c.contact.rolling.mu_static);
  EXPECT_EQ(c.contact.torsion.mu_dynamic, c.contact.rolling.mu_dynamic);
  EXPECT_DOUBLE_EQ(c.damping.background, 0.1 * gamma_n);
  EXPECT_DOUBLE_EQ(c.damping.background_rotational, 0.05 * gamma_n);
  EXPECT_EQ(c.time.steps_per_contact, 50.0);
  EXPECT_EQ(c.time.dt, 0.0);  // 0 selects D3
  EXPECT_EQ(c.disorder.speed, 0.1);
  EXPECT_EQ(c.disorder.duration, 0.0);
  EXPECT_EQ(c.output.interval, 0.01);
  EXPECT_EQ(c.relaxation.duration, 0.0);  // G4: default 0
  EXPECT_EQ(c.contact.lever, swell::kernels::Lever::EffectiveDiameter);  // K3: as MercuryDPM
  EXPECT_EQ(c.contact.coulomb, swell::kernels::CoulombNormalForce::AdhesionCorrected);  // S3
}

TEST(ConfigDefaults, DerivedNumbersMatchModelSection6) {
  // "Useful numbers" of model.md section 6, quoted there to 4-5 significant digits, so the
  // tolerances are half a unit of the last quoted digit.
  const Config c = parse_config("", {});
  const double nu0 = c.initial_volume_fraction();
  EXPECT_NEAR(nu0, 0.05791, 0.5e-5);
  EXPECT_NEAR(std::cbrt(c.growth.target_volume_fraction / nu0), 2.3484, 0.5e-4);  // a_max / a0
  EXPECT_NEAR(std::log(c.growth.target_volume_fraction / nu0) / (3.0 * c.growth.rate), 42.69, 0.5e-2);
  const double dt = swell::contact_duration(c, c.system.radius) / c.time.steps_per_contact;
  EXPECT_NEAR(dt, 4.547e-6, 0.5e-9);
}

TEST(ConfigDefaults, StructDefaultsEqualParsedDefaults) {
  // The struct initializers (used by embedders that never parse) and the parser's defaults agree.
  const Config parsed = parse_config("", {});
  const Config plain{};
  const auto a = swell::config_values(parsed);
  const auto b = swell::config_values(plain);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t q = 0; q < a.size(); ++q)
    EXPECT_EQ(a[q].second, b[q].second) << a[q].first.section << "." << a[q].first.key;
}

TEST(ConfigDefaults, RelativeDefaultsFollowOverriddenNormalStiffnessAndViscosity) {
  const Config c = parse_config("[normal]\nk = 50.0\ngamma = 4e-4\n", {});
  EXPECT_DOUBLE_EQ(c.contact.normal.k1, 0.2 * 50.0);
  EXPECT_DOUBLE_EQ(c.contact.normal.kc, 50.0);
  for (const auto* mode : {&c.contact.sliding, &c.contact.rolling, &c.contact.torsion}) {
    EXPECT_DOUBLE_EQ(mode->k, 0.2 * 50.0);
    EXPECT_DOUBLE_EQ(mode->gamma, 0.25 * 4e-4);
  }
  EXPECT_DOUBLE_EQ(c.damping.background, 0.1 * 4e-4);
  EXPECT_DOUBLE_EQ(c.damping.background_rotational, 0.05 * 4e-4);
  // The same through --set.
  const Config d = parse_config("", {"normal.k=50", "normal.gamma=4e-4"});
  EXPECT_DOUBLE_EQ(d.contact.normal.k1, 10.0);
  EXPECT_DOUBLE_EQ(d.contact.sliding.k, 10.0);
  EXPECT_DOUBLE_EQ(d.damping.background, 4e-5);
}

TEST(ConfigDefaults, ExplicitValuesOverrideRelativeDefaults) {
  const Config c = parse_config("[normal]\nk = 50.0\nk1 = 7.0\n[sliding]\nk = 3.0\n", {});
  EXPECT_EQ(c.contact.normal.k1, 7.0);
  EXPECT_EQ(c.contact.sliding.k, 3.0);
  EXPECT_DOUBLE_EQ(c.contact.rolling.k, 10.0);  // still relative
}

TEST(ConfigDefaults, TorsionMuFollowsRollingMu) {
  const Config c = parse_config("[rolling]\nmu = 0.15\n", {});
  EXPECT_EQ(c.contact.rolling.mu_static, 0.15);
  EXPECT_EQ(c.contact.rolling.mu_dynamic, 0.15);
  EXPECT_EQ(c.contact.torsion.mu_static, 0.15);
  EXPECT_EQ(c.contact.torsion.mu_dynamic, 0.15);
  const Config d = parse_config("[rolling]\nmu_static = 0.2\nmu_dynamic = 0.05\n", {});
  EXPECT_EQ(d.contact.torsion.mu_static, 0.2);
  EXPECT_EQ(d.contact.torsion.mu_dynamic, 0.05);
  const Config e = parse_config("[rolling]\nmu = 0.15\n[torsion]\nmu = 0.02\n", {});
  EXPECT_EQ(e.contact.torsion.mu_static, 0.02);
  EXPECT_EQ(e.contact.rolling.mu_static, 0.15);
}

TEST(ConfigAliases, MuSetsStaticAndDynamic) {
  const Config c = parse_config("[sliding]\nmu = 0.3\n", {});
  EXPECT_EQ(c.contact.sliding.mu_static, 0.3);
  EXPECT_EQ(c.contact.sliding.mu_dynamic, 0.3);
  const Config d = parse_config("[sliding]\nmu = 1\n", {});  // an integer is a number too
  EXPECT_EQ(d.contact.sliding.mu_dynamic, 1.0);
}

TEST(ConfigOptions, TextOptionsSelectTheEnums) {
  const Config c = parse_config(
      "[contact]\nlever = \"half_effective_diameter\"\ncoulomb_normal_force = \"absolute\"\n", {});
  EXPECT_EQ(c.contact.lever, swell::kernels::Lever::HalfEffectiveDiameter);
  EXPECT_EQ(c.contact.coulomb, swell::kernels::CoulombNormalForce::Absolute);
  // A bare word after --set is a string.
  const Config d = parse_config("", {"contact.lever=half_effective_diameter", "contact.coulomb_normal_force=absolute"});
  EXPECT_EQ(d.contact.lever, swell::kernels::Lever::HalfEffectiveDiameter);
  EXPECT_EQ(d.contact.coulomb, swell::kernels::CoulombNormalForce::Absolute);
}

// ---------------------------------------------------------------------------------------------
// --set

TEST(ConfigOverrides, SetWinsOverTheFile) {
  const Config c = parse_config("[normal]\nk = 50.0\n[system]\ndensity = 1000.0\n", {"normal.k=80"});
  EXPECT_EQ(c.contact.normal.k2_hat, 80.0);
  EXPECT_DOUBLE_EQ(c.contact.normal.k1, 16.0);  // relative default of the winning value
  EXPECT_EQ(c.system.density, 1000.0);          // untouched keys of the file stay
}

TEST(ConfigOverrides, LaterSetWinsOverEarlierSet) {
  const Config c = parse_config("", {"growth.rate=0.5", "growth.rate=0.25"});
  EXPECT_EQ(c.growth.rate, 0.25);
}

TEST(ConfigOverrides, SetMuReplacesStaticAndDynamicFromTheFile) {
  const Config c = parse_config("[sliding]\nmu_static = 0.3\nmu_dynamic = 0.2\n", {"sliding.mu=0.5"});
  EXPECT_EQ(c.contact.sliding.mu_static, 0.5);
  EXPECT_EQ(c.contact.sliding.mu_dynamic, 0.5);
  const Config d = parse_config("[sliding]\nmu = 0.5\n", {"sliding.mu_static=0.7"});
  EXPECT_EQ(d.contact.sliding.mu_static, 0.7);
  EXPECT_EQ(d.contact.sliding.mu_dynamic, 0.5);
}

TEST(ConfigOverrides, SetTypesValuesLikeToml) {
  const Config c = parse_config("", {"disorder.damping=true", "disorder.seed=42", "system.radius=4e-4"});
  EXPECT_TRUE(c.disorder.damping);
  EXPECT_EQ(c.disorder.seed, 42u);
  EXPECT_EQ(c.system.radius, 4e-4);
}

TEST(ConfigErrors, BadSetSyntaxIsRejected) {
  for (const std::string bad : {"normal.k", "normalk=3", ".k=3", "normal.=3", "normal=k.3", "=3"}) {
    EXPECT_THAT(error_of("", {bad}), AllOf(HasSubstr("--set '" + bad + "'"), HasSubstr("expected section.key=value")))
        << bad;
  }
}

TEST(ConfigErrors, SetIntoANonSectionIsRejected) {
  EXPECT_THAT(error_of("normal = 5\n", {"normal.k=1"}),
              AllOf(HasSubstr("--set 'normal.k=1'"), HasSubstr("normal is not a section")));
}

TEST(ConfigErrors, SetOfAnUnknownKeyIsRejected) {
  EXPECT_THAT(error_of("", {"normal.stiffness=3"}),
              AllOf(HasSubstr("unknown key 'normal.stiffness'"), HasSubstr("keys of [normal]: k, k1, kc, phi_f, gamma")));
  EXPECT_THAT(error_of("", {"nromal.k=3"}), HasSubstr("unknown section 'nromal'"));
}

// ---------------------------------------------------------------------------------------------
// Syntax, unknown names, types.

TEST(ConfigErrors, TomlSyntaxErrorNamesSourceAndLine) {
  const std::string text = "[system]\nradius = 5e-4\nbox_length = = 0.025\n";
  EXPECT_THAT(error_of(text), MatchesRegex("test\\.toml:3:[0-9]+: TOML syntax error: .*"));
  EXPECT_THAT(error_of("[system\n"), MatchesRegex("test\\.toml:1:[0-9]+: TOML syntax error: .*"));
}

TEST(ConfigErrors, UnknownSectionIsNamed) {
  EXPECT_THAT(error_of("[normall]\nk = 3.0\n"),
              AllOf(HasSubstr("unknown section 'normall'"), HasSubstr("sections: system, growth"),
                    HasSubstr("normal"), HasSubstr("torsion")));
}

TEST(ConfigErrors, UnknownKeyIsNamedWithTheKeysOfItsSection) {
  EXPECT_THAT(error_of("[growth]\nrat = 0.1\n"),
              AllOf(HasSubstr("unknown key 'growth.rat'"), HasSubstr("keys of [growth]: rate, target_volume_fraction")));
  EXPECT_THAT(error_of("[sliding]\nmus = 0.1\n"),
              AllOf(HasSubstr("unknown key 'sliding.mus'"), HasSubstr("mu_static"), HasSubstr("mu_dynamic"),
                    HasSubstr(", mu)")));
  // A top-level key outside every section.
  EXPECT_THAT(error_of("radius = 5e-4\n"), AllOf(HasSubstr("unknown key 'radius'"), HasSubstr("sections:")));
}

TEST(ConfigErrors, MuTogetherWithMuStaticIsRejected) {
  for (const std::string section : {"sliding", "rolling", "torsion"}) {
    EXPECT_THAT(error_of("[" + section + "]\nmu = 0.5\nmu_static = 0.4\n"),
                AllOf(HasSubstr(section + ".mu and " + section + ".mu_static/" + section + ".mu_dynamic are both given"),
                      HasSubstr("use either " + section + ".mu or the pair")))
        << section;
    EXPECT_THAT(error_of("[" + section + "]\nmu = 0.5\nmu_dynamic = 0.4\n"), HasSubstr("are both given"));
  }
}

TEST(ConfigErrors, MuOfTheWrongTypeIsRejected) {
  EXPECT_THAT(error_of("[rolling]\nmu = \"high\"\n"),
              AllOf(HasSubstr("rolling.mu = \"high\""), HasSubstr("wrong type: expected a number")));
}

TEST(ConfigErrors, WrongTypesAreRejected) {
  EXPECT_THAT(error_of("[normal]\nk = \"stiff\"\n"),
              AllOf(HasSubstr("normal.k = \"stiff\""), HasSubstr("has the wrong type: expected a number")));
  EXPECT_THAT(error_of("[normal]\nk = true\n"), AllOf(HasSubstr("normal.k = true"), HasSubstr("expected a number")));
  EXPECT_THAT(error_of("[system]\nn_per_side = 3.5\n"),
              AllOf(HasSubstr("system.n_per_side = 3.5"), HasSubstr("has the wrong type: expected an integer")));
  EXPECT_THAT(error_of("[disorder]\ndamping = 1\n"),
              AllOf(HasSubstr("disorder.damping = 1"), HasSubstr("has the wrong type: expected true or false")));
  EXPECT_THAT(error_of("[contact]\nlever = 3\n"),
              AllOf(HasSubstr("contact.lever = 3"), HasSubstr("has the wrong type: expected one of"),
                    HasSubstr("effective_diameter, half_effective_diameter")));
  EXPECT_THAT(error_of("[contact]\ncoulomb_normal_force = 1.0\n"),
              AllOf(HasSubstr("contact.coulomb_normal_force = 1"), HasSubstr("adhesion_corrected, absolute")));
  // A known section given as a plain value.
  EXPECT_THAT(error_of("normal = 5\n"), HasSubstr("unknown key 'normal'"));
}

TEST(ConfigErrors, TextOptionOutsideItsChoicesIsRejected) {
  EXPECT_THAT(error_of("[contact]\nlever = \"radius\"\n"),
              AllOf(HasSubstr("contact.lever = \"radius\""), HasSubstr("is not allowed: expected one of"),
                    HasSubstr("effective_diameter, half_effective_diameter")));
  EXPECT_THAT(error_of("", {"contact.coulomb_normal_force=signed"}),
              AllOf(HasSubstr("contact.coulomb_normal_force = \"signed\""), HasSubstr("adhesion_corrected, absolute")));
}

TEST(ConfigErrors, NonFiniteNumbersAreRejected) {
  EXPECT_THAT(error_of("[normal]\nk = inf\n"),
              AllOf(HasSubstr("normal.k = inf"), HasSubstr("is not finite: must be > 0")));
  EXPECT_THAT(error_of("[normal]\ngamma = nan\n"),
              AllOf(HasSubstr("normal.gamma = nan"), HasSubstr("is not finite: must be >= 0")));
  EXPECT_THAT(error_of("", {"growth.rate=-inf"}), AllOf(HasSubstr("growth.rate = -inf"), HasSubstr("is not finite")));
}

// ---------------------------------------------------------------------------------------------
// Ranges of single fields: key, value and allowed range in the message.

struct RangeCase {
  std::string key;       // section.key
  std::string value;     // as written in TOML and as printed by the message ({:g})
  std::string allowed;   // the range text
};

class ConfigRange : public ::testing::TestWithParam<RangeCase> {};

TEST_P(ConfigRange, OutOfRangeValueIsRejectedWithKeyValueAndRange) {
  const RangeCase& c = GetParam();
  EXPECT_THAT(error_of("", {c.key + "=" + c.value}),
              AllOf(HasSubstr("config: " + c.key + " = " + c.value + " is out of range"),
                    HasSubstr("must be " + c.allowed)));
}

INSTANTIATE_TEST_SUITE_P(
    EveryBoundedField, ConfigRange,
    ::testing::Values(
        RangeCase{"system.n_per_side", "2", ">= 3 and <= 1000"}, RangeCase{"system.n_per_side", "1001", ">= 3 and <= 1000"},
        RangeCase{"system.box_length", "0", "> 0"}, RangeCase{"system.radius", "-0.001", "> 0"},
        RangeCase{"system.density", "0", "> 0"}, RangeCase{"growth.rate", "-1", "> 0"},
        RangeCase{"growth.target_volume_fraction", "1", "> 0 and < 1"},
        RangeCase{"growth.target_volume_fraction", "0", "> 0 and < 1"},
        RangeCase{"relaxation.duration", "-1", ">= 0"}, RangeCase{"time.steps_per_contact", "1", ">= 2 and <= 1e+06"},
        RangeCase{"time.steps_per_contact", "2e+06", ">= 2 and <= 1e+06"}, RangeCase{"time.dt", "-1e-06", ">= 0"},
        RangeCase{"disorder.speed", "-0.1", ">= 0"}, RangeCase{"disorder.duration", "-1", ">= 0"},
        RangeCase{"disorder.seed", "-1", ">= 0 and <= 9.2e+18"}, RangeCase{"normal.k", "0", "> 0"},
        RangeCase{"normal.k1", "-20", "> 0"}, RangeCase{"normal.kc", "-1", ">= 0"}, RangeCase{"normal.phi_f", "0", "> 0"},
        RangeCase{"normal.gamma", "-0.0002", ">= 0"}, RangeCase{"sliding.k", "0", "> 0"},
        RangeCase{"sliding.gamma", "-1", ">= 0"}, RangeCase{"sliding.mu_static", "-1", ">= 0"},
        RangeCase{"sliding.mu_dynamic", "-1", ">= 0"},
        RangeCase{"rolling.k", "0", "> 0"}, RangeCase{"rolling.gamma", "-1", ">= 0"},
        RangeCase{"rolling.mu_static", "-0.1", ">= 0"}, RangeCase{"rolling.mu_dynamic", "-0.1", ">= 0"},
        RangeCase{"torsion.k", "0", "> 0"}, RangeCase{"torsion.gamma", "-1", ">= 0"},
        RangeCase{"torsion.mu_static", "-0.1", ">= 0"}, RangeCase{"torsion.mu_dynamic", "-0.1", ">= 0"},
        RangeCase{"damping.background", "-1", ">= 0"}, RangeCase{"damping.background_rotational", "-1", ">= 0"},
        RangeCase{"output.interval", "0", "> 0"}, RangeCase{"neighbor.skin", "0", "> 0 and <= 4"},
        RangeCase{"neighbor.skin", "5", "> 0 and <= 4"}, RangeCase{"safety.max_overlap", "0", "> 0 and <= 2"},
        RangeCase{"safety.max_overlap", "2.5", "> 0 and <= 2"}),
    [](const ::testing::TestParamInfo<RangeCase>& param_info) {
      std::string name = param_info.param.key + "_" + std::to_string(param_info.index);
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return name;
    });

// `mu` is an alias of the pair mu_static/mu_dynamic: the message may name the field it was copied
// to, but it must name the mode, the value and the range, from the file and from --set alike.
TEST(ConfigRangeLimits, OutOfRangeMuAliasIsRejected) {
  const std::string pattern = ".*sliding\\.mu(_static|_dynamic)? = -1 is out of range: must be >= 0.*";
  EXPECT_THAT(error_of("[sliding]\nmu = -1\n"), MatchesRegex(pattern));
  EXPECT_THAT(error_of("", {"sliding.mu=-1"}), MatchesRegex(pattern));
}

TEST(ConfigRangeLimits, BoundaryValuesInsideTheRangeAreAccepted) {
  EXPECT_NO_THROW(parse_config("", {"normal.kc=0", "normal.gamma=0", "sliding.mu=0", "damping.background=0",
                                    "neighbor.skin=4", "safety.max_overlap=2", "time.steps_per_contact=1e6"}));
  EXPECT_NO_THROW(parse_config("", {"normal.k1=100"}));  // k1 == k2_hat: the plain linear spring (N1)
}

// ---------------------------------------------------------------------------------------------
// Relations between fields (validate()).

TEST(ConfigRelations, K1AboveKIsRejected) {
  EXPECT_THAT(error_of("", {"normal.k1=200"}),
              AllOf(HasSubstr("normal.k1 = 200"), HasSubstr("must not exceed normal.k = 100"), HasSubstr("k1 <= k2_hat")));
}

TEST(ConfigRelations, RadiusThatDoesNotFitTheLatticeIsRejected) {
  // spacing 0.025 / 12 = 0.00208333: a diameter of 0.0022 does not fit.
  EXPECT_THAT(error_of("", {"system.radius=0.0011"}),
              AllOf(HasSubstr("system.radius = 0.0011 does not fit the lattice"),
                    HasSubstr("box_length/n_per_side = 0.00208333")));
  // Exactly touching neighbours (diameter == spacing) are rejected too: "must be <".
  EXPECT_THAT(error_of("", {"system.box_length=0.024", "system.radius=0.001"}), HasSubstr("does not fit the lattice"));
}

TEST(ConfigRelations, TargetBelowInitialVolumeFractionIsRejected) {
  EXPECT_THAT(error_of("", {"growth.target_volume_fraction=0.05"}),
              AllOf(HasSubstr("growth.target_volume_fraction = 0.05 must exceed the initial volume fraction 0.0579058")));
  EXPECT_THAT(error_of("", {"growth.target_volume_fraction=0.0579058"}), HasSubstr("must exceed the initial volume fraction"));
}

TEST(ConfigRelations, InteractionRangeAboveHalfTheBoxIsRejected) {
  // n = 3: a_max = L (0.75 * 3 / (4 pi 27))^(1/3) = 0.188 L; with skin 2 a_max the range is 0.75 L.
  EXPECT_THAT(error_of("", with(kSmallLattice, {"neighbor.skin=2"})),
              AllOf(HasSubstr("growth.target_volume_fraction = 0.75 with system.n_per_side = 3"),
                    HasSubstr("interaction range"), HasSubstr("not below half the box 0.003125")));
  EXPECT_NO_THROW(parse_config("", kSmallLattice));  // 2.25 a_max = 0.42 L is fine
}

TEST(ConfigRelations, FixedTimeStepAboveStabilityLimitIsRejected) {
  const Config c = parse_config("", {});
  const double limit = swell::stability_limit(c, c.system.radius);
  EXPECT_THAT(error_of("", {"time.dt=0.001"}),
              AllOf(HasSubstr("time.dt = 0.001 is above the stability limit"), HasSubstr("must be <")));
  EXPECT_NO_THROW(parse_config("", {"time.dt=" + std::to_string(0.5 * limit)}));
}

TEST(ConfigRelations, TooFewStepsPerContactIsRejected) {
  // With the default stiffnesses t_c/2 = (pi/2) sqrt(m_ij/k) is below the limit 2 sqrt(m_ij/k), so
  // the range check (>= 2) is the only guard; a stiffer adhesion spring (kc = 4k) halves the
  // limit and makes n_c = 2 unstable.
  EXPECT_THAT(error_of("", {"time.steps_per_contact=2", "normal.kc=400"}),
              AllOf(HasSubstr("time.steps_per_contact = 2 gives dt ="), HasSubstr("above the stability limit")));
  EXPECT_THAT(error_of("", {"time.steps_per_contact=3", "sliding.k=200"}), HasSubstr("time.steps_per_contact = 3"));
}

TEST(ConfigErrors, UnreadableFileIsNamed) {
  try {
    swell::load_config("/nonexistent/swell/config.toml", {});
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read config file '/nonexistent/swell/config.toml'"));
  }
}

TEST(ConfigErrors, DirectoryAsConfigFileIsRejected) {
  // A directory opens as an ifstream on Linux and reads as empty text; it must not silently
  // give the defaults.
  const std::string dir = SWELL_TEST_DATA;
  try {
    swell::load_config(dir, {});
    ADD_FAILURE() << "no ConfigError: a directory was read as an empty config";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot read config file '" + dir + "'"));
  }
}

TEST(ConfigErrors, ConfigFileIsReadAndNamedInSyntaxErrors) {
  const std::string path = ::testing::TempDir() + "swell_test_config_syntax.toml";
  {
    std::ofstream out(path);
    out << "[growth]\nrate = 0.5\n\n[normal\n";
  }
  try {
    swell::load_config(path, {});
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ":4:"));
  }
  {
    std::ofstream out(path);
    out << "[growth]\nrate = 0.5\n";
  }
  EXPECT_EQ(swell::load_config(path, {"normal.k=50"}).growth.rate, 0.5);
  std::remove(path.c_str());
}

TEST(ConfigErrors, UnknownKernelIsNamed) {
  EXPECT_EQ(swell::parse_kernel_kind("reference"), swell::KernelKind::Reference);
  try {
    swell::parse_kernel_kind("warp");
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("--kernel warp"), HasSubstr("reference, simd")));
  }
}

TEST(ConfigErrors, SimulationValidatesItsConfig) {
  Config c = parse_config("", kSmallLattice);
  c.contact.normal.k1 = 2.0 * c.contact.normal.k2_hat;  // edited after parsing
  EXPECT_THROW(swell::Simulation{c}, ConfigError);
}

// ---------------------------------------------------------------------------------------------
// to_toml

void expect_same_config(const Config& a, const Config& b) {
  const auto va = swell::config_values(a);
  const auto vb = swell::config_values(b);
  ASSERT_EQ(va.size(), vb.size());
  for (std::size_t q = 0; q < va.size(); ++q) {
    EXPECT_EQ(va[q].first.section, vb[q].first.section);
    EXPECT_EQ(va[q].first.key, vb[q].first.key);
    EXPECT_EQ(va[q].second, vb[q].second) << va[q].first.section << "." << va[q].first.key << ": "
                                          << swell::format_value(va[q].second) << " vs "
                                          << swell::format_value(vb[q].second);
  }
}

TEST(ConfigToml, DefaultsRoundTrip) {
  const Config c = parse_config("", {});
  expect_same_config(parse_config(swell::to_toml(c), {}), c);
}

TEST(ConfigToml, NonDefaultValuesRoundTripExactly) {
  const Config c = parse_config(
      "", {"system.n_per_side=5", "system.box_length=0.0104166666666666667", "system.radius=4.1234567890123e-4",
           "growth.rate=0.1", "growth.target_volume_fraction=0.6", "normal.k=123.456", "normal.k1=0.1",
           "normal.gamma=3.3e-4", "sliding.mu_static=0.7", "sliding.mu_dynamic=0.3", "rolling.mu=0.05",
           "disorder.seed=9000000000000000000", "disorder.damping=true", "disorder.duration=0.5",
           "contact.lever=half_effective_diameter", "contact.coulomb_normal_force=absolute", "time.dt=1e-7",
           "relaxation.duration=1.5"});
  const std::string text = swell::to_toml(c);
  const Config back = parse_config(text, {});
  expect_same_config(back, c);
  EXPECT_EQ(back.disorder.seed, 9000000000000000000ull);
  EXPECT_EQ(back.system.radius, 4.1234567890123e-4);
  // Every key appears once in the output, in its section.
  for (const auto& [info, value] : swell::config_values(c)) {
    (void)value;
    EXPECT_THAT(text, HasSubstr("\n" + info.key + " = ")) << info.key;
  }
  EXPECT_THAT(text, HasSubstr("[contact]"));
}

}  // namespace
