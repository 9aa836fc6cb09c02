#pragma once
// The training set both cell benchmarks start from: what a fresh store collects on first
// use, randomised training cycles on fresh simulated worlds. One definition, so that
// bench_cell and bench_strategies measure on the same models.
#include <cstdint>
#include <random>

#include "granular/cell/simulated_cell.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/trainer.hpp"

namespace granular::bench {

/// Runs `cycles` training cycles into `store`: cycle i on a fresh world of seed 1000 + i
/// holding 1000-3500 mg (uniform; the draws and the trainer's choices from one generator
/// seeded 11, so every run of a benchmark trains the same set). `wrap(i, cell, run)` is
/// called per cycle with the cell and a callable that runs the cycle: a caller times it,
/// or catches its failure; it must call run() once. Throws what run() throws and wrap lets
/// through.
template <class Wrap>
void train_bench_store(const supervisor::CellConfig& cell_config, store::TrialStore& store,
                       int cycles, Wrap&& wrap) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> mass(1000.0, 3500.0);
  for (int i = 0; i < cycles; ++i) {
    supervisor::SimulatedCellOptions o;
    o.container_mg = mass(rng);
    o.seed = 1000 + static_cast<std::uint64_t>(i);
    cell::SimulatedCell c(cell_config, o);
    wrap(i, c,
         [&] { supervisor::Trainer(c.clock(), c.config(), c.ports(), store).run_cycle(rng); });
  }
}

}  // namespace granular::bench
