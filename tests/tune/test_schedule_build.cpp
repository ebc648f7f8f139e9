// A gain schedule built on small grids (tune/schedule.hpp): every point is what tune() gives
// alone at that task (oracle strategy, and surrogate-then-oracle on the test model), in any
// thread count; the where-disagree refinement refines exactly where it says; infeasible
// points are kept and marked; grids the model or the plant cannot serve are refused before
// any work; the default surrogate's domain holds the grid.
#include <flextune/tune/schedule.hpp>
#include <flextune/util/units.hpp>

#include "check.hpp"

#include <cstdio>
#include <vector>

using namespace flextune;

namespace {

// tune() alone at the point's task, with the study's request.
tune::TuneSummary alone(const tune::TuneRequest& base, const tune::SchedulePoint& p,
                        tune::Strategy strategy) {
  tune::TuneRequest r = base;
  r.strategy = strategy;
  r.task.theta_ref_rad = util::deg_to_rad(p.theta_ref_deg);
  r.task.payload_mass_kg = p.payload_kg;
  r.arm.payload_mass_kg = p.payload_kg;
  return tune::tune(r);
}

// Every point equals tune() alone there: the tuned Kvc, the objective, the cost.
void check_points_are_tune(const tune::Schedule& s, const tune::TuneRequest& base,
                           tune::Strategy strategy) {
  for (const tune::SchedulePoint& p : s.points) {
    const tune::TuneSummary t = alone(base, p, strategy);
    std::printf("  theta %g Mt %g: kvc %.9g (alone %.9g), J %.9g, %ld oracle runs\n",
                p.theta_ref_deg, p.payload_kg, p.gains[2], t.kvc, p.objective_oracle,
                p.oracle_evaluations);
    CHECK(p.gains[2] == t.kvc);
    CHECK(p.gains[0] == base.task.gains.kp_V_per_rad &&
          p.gains[1] == base.task.gains.kd_V_s_per_rad);
    CHECK(p.objective_oracle == t.objective_oracle);
    CHECK(p.feasible == t.feasible);
    CHECK(p.oracle_evaluations == t.oracle_evaluations);
    CHECK(p.strategy == tune::strategy_name(strategy));
  }
}

}  // namespace

int main() {
  const tune::ScheduleGrid grid_3x2 =
      tune::parse_grid_items({"theta_ref_deg=10:20:5", "payload_kg=0.3:0.4:0.1"}, "--grid");

  // --- The oracle strategy: 3 x 2 points, each tune()'s, in either thread count.
  {
    const tune::Study study = tune::parse_study({{"strategy", "oracle"}}, "oracle study");
    std::vector<std::pair<std::size_t, std::size_t>> progress;
    tune::ScheduleOptions options;
    options.threads = 2;
    options.progress = [&](std::size_t done, std::size_t total) {
      progress.push_back({done, total});
    };
    const tune::Schedule s = tune::build_schedule(study, grid_3x2, options);
    std::printf("oracle strategy, %u threads: %s", s.threads, s.brief_report().c_str());
    CHECK(s.points.size() == 6 && s.threads == 2);
    CHECK(s.at(1, 0).theta_ref_deg == 15 && s.at(1, 0).payload_kg == 0.3);
    CHECK(s.at(2, 1).theta_ref_deg == 20 && s.at(2, 1).payload_kg == 0.4);
    check_points_are_tune(s, study.request, tune::Strategy::oracle);
    CHECK(s.feasible_count() == 6);
    long sum = 0;
    for (const auto& p : s.points) sum += p.oracle_evaluations;
    CHECK(s.oracle_evaluations == sum);
    CHECK(progress.size() == 6);
    for (std::size_t k = 0; k < progress.size(); ++k) {
      CHECK(progress[k].first == k + 1 && progress[k].second == 6);
    }
    options.threads = 1;
    const tune::Schedule one = tune::build_schedule(study, grid_3x2, options);
    for (std::size_t k = 0; k < 6; ++k) CHECK(one.points[k].gains == s.points[k].gains);
    // The study travels with the schedule.
    CHECK(s.study == study.source && s.study_source == "oracle study" && s.strategy == "oracle");
  }

  const surrogate::Model model = surrogate::Model::load(FLEXTUNE_TEST_MODEL);
  const tune::ScheduleGrid grid_2x2 =
      tune::parse_grid_items({"theta_ref_deg=10:20:10", "payload_kg=0.3:0.4:0.1"}, "--grid");
  tune::Study study = tune::parse_study(nlohmann::json::object(), "default study");
  study.request.model = &model;

  // --- Surrogate-then-oracle on the test model: each point tune()'s (the refinement at
  // every point, the default).
  tune::Schedule every;
  {
    every = tune::build_schedule(study, grid_2x2);
    std::printf("surrogate-then-oracle: %s", every.brief_report().c_str());
    CHECK(every.refinement == "every-point");
    check_points_are_tune(every, study.request, tune::Strategy::surrogate_then_oracle);
    for (const auto& p : every.points) CHECK(p.surrogate_evaluations > 0 && !p.refined);
  }
  // --- where-disagree: with a tolerance nothing meets, every point is refined and ends as
  // every_point's (its cost adds the surrogate strategy's first try); with one everything
  // meets, no point is refined and each is the surrogate strategy's answer.
  {
    tune::ScheduleOptions o;
    o.refinement = tune::Refinement::where_disagree;
    o.disagreement_tolerance = 1e-12;
    const tune::Schedule all = tune::build_schedule(study, grid_2x2, o);
    for (std::size_t k = 0; k < 4; ++k) {
      const tune::TuneSummary first =
          alone(study.request, all.points[k], tune::Strategy::surrogate);
      CHECK(all.points[k].refined);
      CHECK(all.points[k].gains == every.points[k].gains);
      CHECK(all.points[k].oracle_evaluations ==
            every.points[k].oracle_evaluations + first.oracle_evaluations);
    }
    o.disagreement_tolerance = 10;
    const tune::Schedule none = tune::build_schedule(study, grid_2x2, o);
    for (const auto& p : none.points) {
      const tune::TuneSummary first = alone(study.request, p, tune::Strategy::surrogate);
      CHECK(first.feasible);  // (else the point would be refined)
      CHECK(!p.refined && p.strategy == "surrogate");
      CHECK(p.gains[2] == first.kvc && p.oracle_evaluations == first.oracle_evaluations);
    }
  }

  // --- A point that cannot be feasible is kept, marked, with its least-violating gains.
  {
    const tune::Study impossible = tune::parse_study({{"strategy", "oracle"},
                                                      {"oracle_budget", 8},
                                                      {"requirements", {{"settling_time_s", 0.1}}}},
                                                     "impossible study");
    const tune::ScheduleGrid line =
        tune::parse_grid_items({"theta_ref_deg=10:20:10", "payload_kg=0.4:0.4:0.1"}, "--grid");
    const tune::Schedule s = tune::build_schedule(impossible, line);
    CHECK(s.points.size() == 2 && s.feasible_count() == 0);
    for (const auto& p : s.points) {
      CHECK(!p.feasible && p.requirements.size() == 1 && !p.requirements[0].holds);
      CHECK(p.requirements[0].margin < 0);
    }
    CHECK(s.brief_report().find("NOT FEASIBLE at theta_ref_deg 10, payload_kg 0.4: requirements "
                                "violated settling_time_s") != std::string::npos);
    CHECK_THROWS(s.evaluate(15, 0.4), tune::ScheduleInfeasible);
    // The file keeps them: it loads, and still refuses.
    CHECK_THROWS(tune::Schedule::from_json(s.to_json(), "kept").evaluate(10, 0.4),
                 tune::ScheduleInfeasible);
  }

  // --- Refused before any work.
  {
    tune::Study wide = study;
    const tune::ScheduleGrid beyond =
        tune::parse_grid_items({"theta_ref_deg=5:30:5", "payload_kg=0.3:0.4:0.1"}, "--grid");
    CHECK_THROWS_WITH(tune::build_schedule(wide, beyond),
                      "the schedule's grid theta_ref_deg = 5:30:5 reaches outside the "
                      "surrogate's domain [5, 25]");
    const tune::ScheduleGrid heavy =
        tune::parse_grid_items({"theta_ref_deg=10:20:10", "payload_kg=0.3:0.6:0.1"}, "--grid");
    CHECK_THROWS_WITH(
        tune::build_schedule(wide, heavy),
        "payload_kg = 0.3:0.6:0.1 reaches outside the surrogate's domain [0.25, 0.5]");
    const tune::Study robust = tune::parse_study(
        {{"strategy", "oracle"}, {"uncertain", {{"payload_kg", {{"min", 0.3}, {"max", 0.4}}}}}},
        "robust study");
    CHECK_THROWS_WITH(tune::build_schedule(robust, grid_2x2),
                      "uncertain: a schedule tunes the nominal plant at every grid point");
    tune::ScheduleOptions o;
    o.threads = 1000;
    CHECK_THROWS_WITH(tune::build_schedule(wide, grid_2x2, o),
                      "ScheduleOptions::threads = 1000: must be <= 256");
    o = {};
    o.disagreement_tolerance = 0;
    CHECK_THROWS_WITH(tune::build_schedule(wide, grid_2x2, o),
                      "disagreement_tolerance = 0: must be in (0, 10]");
  }

  // --- The default surrogate for a schedule holds the grid; inside the default domain it is
  // the default's (so one cached model serves both).
  {
    const tune::TuneRequest& r = study.request;
    const tune::DefaultSurrogateOptions inside = tune::default_surrogate_options(
        r, tune::parse_grid_items({"theta_ref_deg=5:25:5", "payload_kg=0.25:0.5:0.05"}, "g"));
    CHECK(inside.domain == data::Domain::arm_default());
    const tune::DefaultSurrogateOptions wider = tune::default_surrogate_options(
        r, tune::parse_grid_items({"theta_ref_deg=2:30:4", "payload_kg=0:0.6:0.1"}, "g"));
    const data::Variable& th = wider.domain.variables[wider.domain.index("theta_ref_deg")];
    const data::Variable& mt = wider.domain.variables[wider.domain.index("payload_kg")];
    CHECK(th.lower == 2 && th.upper == 30 && mt.lower == 0 && mt.upper == 0.6);
    CHECK(wider.domain.variables[wider.domain.index("kvc")].upper == 1e6);
    CHECK_THROWS_WITH(
        tune::default_surrogate_options(
            r, tune::parse_grid_items({"theta_ref_deg=-20:-10:5", "payload_kg=0.3:0.4:0.1"}, "g")),
        "the default surrogate models steps with theta_ref > 0 only");
  }
  return flextune_test::report();
}
