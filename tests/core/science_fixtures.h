// Data sets drawn from the simulated testbed for the science tests.
#pragma once

#include "test_models.h"
#include "vgm/io/dataset.h"
#include "vgm/sim/collect.h"
#include "vgm/io/grid.h"

namespace vgm::testing {

inline NominalSystem TestbedSystem() {
  return ReadNominalSystem(SourcePath("data/testbed")).value();
}

inline std::vector<Eigen::Vector3d> TestbedGrid() {
  return ReadGrid(SourcePath("data/testbed/grid.json")).value();
}

struct SimulatedData {
  SimulatedTruth truth;
  Collection collection;
  Dataset dataset;
  DatasetTruth dataset_truth;
};

inline SimulatedData Simulate(const std::string& errors, uint64_t seed) {
  const NominalSystem nominal = TestbedSystem();
  SimulatedTruth truth = SimulatedTruth::Draw(nominal, ErrorSources::Parse(errors).value(), seed);
  Collection c = CollectGrid(truth, TestbedGrid(), seed).value();
  Dataset dataset{"sim", nominal, c.train, c.test};
  DatasetTruth dataset_truth{truth, c.test_p_true_Rover};
  return {truth, c, dataset, dataset_truth};
}

}  // namespace vgm::testing
