// parallel.adapt_threads (sim/thread_tuner.hpp): the team size follows the measured step times.
// Here the step times are given (a model of the machine), so each decision is certain.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "sim/thread_tuner.hpp"

using surge::sim::ThreadTuner;

namespace {
ThreadTuner::Options opts(int threads, double interval = 1.0, int window = 8) {
    ThreadTuner::Options o;
    o.max_threads = threads;
    o.enabled = true;
    o.interval = interval;
    o.window = window;
    return o;
}
// Runs `steps` steps, each taking cost(step, team) seconds.
void drive(ThreadTuner& t, int steps, const std::function<double(int, int)>& cost,
           int first_step = 0) {
    for (int s = first_step; s < first_step + steps; ++s) t.record(t.team(), cost(s, t.team()));
}
}  // namespace

TEST(ThreadTuner, KeepsTheFullTeamWhenItIsFaster) {
    ThreadTuner t(opts(2));
    drive(t, 2000, [](int, int team) { return team == 2 ? 0.01 : 0.0175; });
    const auto s = t.stats();
    EXPECT_EQ(s.final_team, 2);
    EXPECT_EQ(s.switches, 0);
    // Only the trials ran on one thread. The first comes after the first window (8 steps);
    // each that loses puts the next off twice as long, from 1 s (100 steps of 10 ms) to 4 s:
    // trials end at steps 16, 124, 332, 740, 1148, 1556 and 1964.
    EXPECT_EQ(s.trials, 7);
    EXPECT_EQ(s.steps.at(1), 8 * 7);
}

TEST(ThreadTuner, DropsAThreadWhenTheMachineIsBusy) {
    // A busy core: two threads wait for each other at every barrier.
    ThreadTuner t(opts(2));
    drive(t, 2000, [](int, int team) { return team == 2 ? 0.04 : 0.02; });
    const auto s = t.stats();
    EXPECT_EQ(s.final_team, 1);
    EXPECT_EQ(s.switches, 1);  // the first trial, after the first window; later trials of 2 lose
    // The first window, then the trials (the last may be under way when the steps end).
    EXPECT_LE(s.steps.at(2), 8 + 8 * s.trials);
}

TEST(ThreadTuner, FollowsTheLoadAsItComesAndGoes) {
    // Steps 0-999 quiet, 1000-2999 a busy core, 3000-4999 quiet again.
    auto cost = [](int step, int team) {
        const bool busy = step >= 1000 && step < 3000;
        if (team == 2) return busy ? 0.04 : 0.01;
        return busy ? 0.02 : 0.0175;
    };
    ThreadTuner t(opts(2));
    drive(t, 1000, cost);
    EXPECT_EQ(t.stats().final_team, 2);
    drive(t, 2000, cost, 1000);
    EXPECT_EQ(t.stats().final_team, 1);
    drive(t, 2000, cost, 3000);
    EXPECT_EQ(t.stats().final_team, 2);
    EXPECT_GE(t.stats().switches, 2);
}

TEST(ThreadTuner, OneSlowStepDecidesNothing) {
    // Every 8th step of the full team is delayed 10x (a page fault, a frame): the medians
    // ignore it, so the team stays although the mean of a window would favour a trial.
    ThreadTuner t(opts(2));
    drive(t, 2000, [](int step, int team) {
        if (team == 1) return 0.0175;
        return step % 8 == 0 ? 0.1 : 0.01;
    });
    EXPECT_EQ(t.stats().final_team, 2);
    EXPECT_EQ(t.stats().switches, 0);
}

TEST(ThreadTuner, ClimbsToTheFastestTeamBetweenOneAndTheMaximum) {
    // Eight threads asked for; three step fastest (other programs hold five cores).
    ThreadTuner t(opts(8));
    drive(t, 20000, [](int, int team) { return 0.01 * (1.0 + std::abs(team - 3)); });
    EXPECT_EQ(t.stats().final_team, 3);
    for (const auto& [team, n] : t.stats().steps) {
        EXPECT_GE(team, 1);
        EXPECT_LE(team, 8);
    }
}

TEST(ThreadTuner, StartsAtTheCoresAndTriesAboveThem) {
    // Four threads asked for on two cores: the run starts with two (four would wait for each
    // other, and three against four gains too little to be kept), and trials go both ways.
    ThreadTuner::Options o = opts(4);
    o.start_threads = 2;
    ThreadTuner t(o);
    EXPECT_EQ(t.team(), 2);
    drive(t, 3000, [](int, int team) { return team == 2 ? 0.01 : team == 1 ? 0.0175 : 0.02; });
    const auto s = t.stats();
    EXPECT_EQ(s.final_team, 2);
    EXPECT_GT(s.steps.at(1), 0);
    EXPECT_GT(s.steps.at(3), 0);
    EXPECT_EQ(s.steps.count(4), 0u);
    // Where more threads do pay, the tuner climbs above the start.
    ThreadTuner u(o);
    drive(u, 20000, [](int, int team) { return 0.04 / team; });
    EXPECT_EQ(u.stats().final_team, 4);
}

TEST(ThreadTuner, StepsOfAnotherTeamAreNotCounted) {
    // The renderer's share of the cores runs some steps with a thread fewer: those say nothing
    // about the team the tuner chose.
    // Two ways of getting it wrong, each with costs that would make the tuner switch: the
    // foreign one-thread steps counted as steps of the chosen team (slow ones: the chosen team
    // would look slower than a genuine one-thread team), or as one-thread trial steps (fast
    // ones: one thread would look faster). A genuine one-thread step costs `one`; a trial of
    // one thread meets foreign steps too, which are then one-thread steps like its own.
    struct Scenario {
        double foreign, one;
    };
    for (const Scenario& c : {Scenario{0.5, 0.02}, Scenario{0.001, 0.5}}) {
        ThreadTuner t(opts(2));
        for (int s = 0; s < 4000; ++s) {
            // Two steps in three: more than the tuner's medians would shrug off.
            const bool foreign = s % 3 != 0 && t.team() == 2;
            const int team = foreign ? 1 : t.team();
            t.record(team, foreign ? c.foreign : team == 2 ? 0.01 : c.one);
        }
        EXPECT_EQ(t.stats().final_team, 2) << c.foreign;
        EXPECT_EQ(t.stats().switches, 0) << c.foreign;
        EXPECT_GT(t.stats().trials, 0) << "the tuner never tried another team";
    }
}

TEST(ThreadTuner, DisabledOrOneThreadMeansTheGivenTeam) {
    ThreadTuner::Options off = opts(2);
    off.enabled = false;
    ThreadTuner a(off);
    drive(a, 500, [](int, int team) { return team == 2 ? 1.0 : 0.001; });
    EXPECT_EQ(a.stats().final_team, 2);
    EXPECT_EQ(a.stats().trials, 0);
    EXPECT_EQ(a.stats().steps.at(2), 500);

    ThreadTuner b(opts(1));
    drive(b, 500, [](int, int) { return 0.01; });
    EXPECT_EQ(b.stats().final_team, 1);
    EXPECT_EQ(b.stats().trials, 0);
}
