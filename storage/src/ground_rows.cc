#include "ground_rows.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "vgm/io/text.h"

namespace vgm::ground_rows {

const std::vector<std::string>& Migrations() {
  static const std::vector<std::string> migrations = {
      R"sql(
CREATE TABLE images (
  id INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  camera TEXT NOT NULL CHECK (camera IN ('left', 'right')),
  cursor INTEGER NOT NULL,
  sha256 TEXT NOT NULL,
  png BLOB NOT NULL,
  ok INTEGER NOT NULL CHECK (ok IN (0, 1)),
  reason TEXT NOT NULL,
  received_unix_ms INTEGER NOT NULL,
  UNIQUE (plan_sequence, pose_index, camera)
);
CREATE TABLE readings (
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  q_commanded TEXT NOT NULL,
  q_measured TEXT NOT NULL,
  unix_ms INTEGER NOT NULL,
  PRIMARY KEY (plan_sequence, pose_index)
);
CREATE TABLE outcomes (
  cursor INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  state TEXT NOT NULL,
  reason TEXT NOT NULL,
  poses_done INTEGER NOT NULL,
  poses_total INTEGER NOT NULL,
  unix_ms INTEGER NOT NULL
);
CREATE TABLE detections (
  image_id INTEGER PRIMARY KEY REFERENCES images (id),
  found INTEGER NOT NULL CHECK (found IN (0, 1)),
  u REAL NOT NULL,
  v REAL NOT NULL,
  confidence REAL NOT NULL,
  reason TEXT NOT NULL
);
CREATE TABLE samples (
  id INTEGER PRIMARY KEY,
  plan_sequence INTEGER NOT NULL,
  pose_index INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  q TEXT NOT NULL,
  ul REAL NOT NULL, vl REAL NOT NULL, ur REAL NOT NULL, vr REAL NOT NULL,
  UNIQUE (plan_sequence, pose_index)
);
CREATE INDEX samples_by_target ON samples (target_id, id);
CREATE TABLE correction_vectors (
  sample_id INTEGER PRIMARY KEY REFERENCES samples (id),
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  dx REAL NOT NULL, dy REAL NOT NULL, dz REAL NOT NULL
);
CREATE TABLE models (
  id INTEGER PRIMARY KEY,
  algorithm TEXT NOT NULL,
  sample_count INTEGER NOT NULL,
  last_sample_id INTEGER NOT NULL,
  files TEXT NOT NULL,
  report TEXT NOT NULL,
  residual_before REAL NOT NULL,
  residual_after REAL NOT NULL,
  residual_unit TEXT NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE INDEX models_by_algorithm ON models (algorithm, id);
CREATE TABLE targets (
  id INTEGER PRIMARY KEY,
  name TEXT NOT NULL UNIQUE,
  ul REAL NOT NULL, vl REAL NOT NULL, ur REAL NOT NULL, vr REAL NOT NULL,
  correlation_score REAL NOT NULL,
  designated_by TEXT NOT NULL,
  image_plan INTEGER NOT NULL,
  image_pose INTEGER NOT NULL,
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE TABLE proposals (
  id INTEGER PRIMARY KEY,
  target_id INTEGER NOT NULL REFERENCES targets (id),
  algorithm TEXT NOT NULL,
  model_id INTEGER NOT NULL REFERENCES models (id),
  online_samples INTEGER NOT NULL,
  q TEXT NOT NULL,
  predicted_residual_mm REAL NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('open', 'approved', 'rejected')),
  note TEXT NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
CREATE INDEX proposals_by_target ON proposals (target_id, id);
CREATE TABLE decisions (
  id INTEGER PRIMARY KEY,
  proposal_id INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  user TEXT NOT NULL,
  approve INTEGER NOT NULL CHECK (approve IN (0, 1)),
  reason TEXT NOT NULL,
  unix_ms INTEGER NOT NULL
);
CREATE TABLE plans (
  sequence INTEGER PRIMARY KEY,
  sol INTEGER NOT NULL,
  plan_id TEXT NOT NULL UNIQUE,
  kind TEXT NOT NULL CHECK (kind IN ('calibration', 'move')),
  proposal_id INTEGER NOT NULL,
  target_id INTEGER NOT NULL,
  approved_by TEXT NOT NULL,
  reason TEXT NOT NULL,
  signed_plan BLOB NOT NULL,
  state TEXT NOT NULL,
  rover_reason TEXT NOT NULL,
  poses INTEGER NOT NULL,
  created_unix_ms INTEGER NOT NULL
);
-- At most one live plan per sol: the database, not the server's threads, decides a race.
CREATE UNIQUE INDEX plans_one_per_sol ON plans (sol) WHERE state != 'rejected';
CREATE TABLE audit (
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  unix_ms INTEGER NOT NULL,
  user TEXT NOT NULL,
  action TEXT NOT NULL,
  detail TEXT NOT NULL
);
CREATE TRIGGER audit_append_only_update BEFORE UPDATE ON audit
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TRIGGER audit_append_only_delete BEFORE DELETE ON audit
  BEGIN SELECT RAISE(ABORT, 'the audit log is append-only'); END;
CREATE TABLE meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);
)sql",
      // 2: where each proposal expects the fiducial, for the review client's overlay.
      R"sql(
ALTER TABLE proposals ADD COLUMN predicted TEXT NOT NULL DEFAULT '';
-- A plan's progress is read per plan on every timeline.
CREATE INDEX outcomes_by_plan ON outcomes (plan_sequence, cursor);
)sql",
      // 3: a target's history is read a page of its proposals at a time.
      R"sql(
CREATE INDEX decisions_by_target ON decisions (target_id, proposal_id);
CREATE INDEX plans_by_target ON plans (target_id, proposal_id);
)sql",
      // 4: which way the controller drove each joint to a pose (backlash), as the rover reports
      // it: '' where it did not.
      R"sql(
ALTER TABLE readings ADD COLUMN approach TEXT NOT NULL DEFAULT '';
ALTER TABLE samples ADD COLUMN approach TEXT NOT NULL DEFAULT '';
)sql",
      // 5: the side each joint's command is aimed to be driven from (a backlash model's), which
      // the approved move asks the rover for: '' where the proposal assumes none.
      R"sql(
ALTER TABLE proposals ADD COLUMN approach TEXT NOT NULL DEFAULT '';
)sql",
  };
  return migrations;
}

std::string FormatVector(const Eigen::VectorXd& q) {
  std::string out;
  char number[32];
  for (int i = 0; i < q.size(); ++i) {
    std::snprintf(number, sizeof(number), "%.17g", q[i]);
    if (i > 0) out += ',';
    out += number;
  }
  return out;
}

Status Damaged(const std::string& table, const std::string& row, const std::string& column,
               const std::string& what) {
  return Internal("ground.db: table " + table + ", row " + row + ": column '" + column +
                  "': " + what);
}

StatusOr<Eigen::VectorXd> ParseVector(const std::string& text, const std::string& table,
                                      const std::string& row, const std::string& column) {
  std::vector<double> values;
  if (!text.empty()) {
    for (std::string_view cell : Split(text, ',')) {
      const std::optional<double> value = ParseDouble(cell);
      if (!value || !std::isfinite(*value)) {
        return Damaged(table, row, column, "'" + std::string(cell) + "' is not a finite number");
      }
      values.push_back(*value);
    }
  }
  return Eigen::VectorXd(
      Eigen::Map<Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size())));
}

// A column of joint sides (approach): -1, 0 or 1 each, as the rover reports and is asked for.
StatusOr<Eigen::VectorXd> ParseSides(const std::string& text, const std::string& table,
                                     const std::string& row) {
  VGM_ASSIGN_OR_RETURN(Eigen::VectorXd sides, ParseVector(text, table, row, "approach"));
  for (Eigen::Index j = 0; j < sides.size(); ++j) {
    if (sides[j] != -1 && sides[j] != 0 && sides[j] != 1) {
      return Damaged(
          table, row, "approach",
          "side " + std::to_string(j + 1) + " is " + FormatDouble(sides[j]) + ", not -1, 0 or 1");
    }
  }
  return sides;
}

bool IsUniqueViolation(const Status& status) {
  return status.message().find("UNIQUE constraint failed") != std::string::npos;
}

constexpr int kPredictedNumbers = 22;

std::string FormatPredicted(const std::optional<PredictedFiducial>& predicted) {
  if (!predicted) return "";
  Eigen::VectorXd x(kPredictedNumbers);
  x.segment<3>(0) = predicted->p_Rover;
  for (int r = 0; r < 3; ++r) x.segment<3>(3 + 3 * r) = predicted->covariance_m2.row(r);
  int i = 12;
  for (const ImagePrediction* image : {&predicted->left, &predicted->right}) {
    x.segment<2>(i) = image->uv;
    x[i + 2] = image->covariance_px2(0, 0);
    x[i + 3] = image->covariance_px2(0, 1);
    x[i + 4] = image->covariance_px2(1, 1);
    i += 5;
  }
  return FormatVector(x);
}

StatusOr<std::optional<PredictedFiducial>> ParsePredicted(const std::string& text,
                                                          const std::string& row) {
  VGM_ASSIGN_OR_RETURN(const Eigen::VectorXd x, ParseVector(text, "proposals", row, "predicted"));
  if (x.size() == 0) return std::optional<PredictedFiducial>();
  if (x.size() != kPredictedNumbers) {
    return Damaged("proposals", row, "predicted",
                   std::to_string(x.size()) + " numbers, not " + std::to_string(kPredictedNumbers));
  }
  PredictedFiducial p;
  p.p_Rover = x.segment<3>(0);
  for (int r = 0; r < 3; ++r) p.covariance_m2.row(r) = x.segment<3>(3 + 3 * r);
  int i = 12;
  for (ImagePrediction* image : {&p.left, &p.right}) {
    image->uv = x.segment<2>(i);
    image->covariance_px2 << x[i + 2], x[i + 3], x[i + 3], x[i + 4];
    i += 5;
  }
  return std::optional<PredictedFiducial>(p);
}

GroundImage ReadImage(sqlite::Statement& s, int c) {
  GroundImage i;
  i.id = s.Int(c);
  i.plan_sequence = static_cast<uint64_t>(s.Int(c + 1));
  i.pose_index = static_cast<int>(s.Int(c + 2));
  i.camera = s.Text(c + 3);
  i.cursor = static_cast<uint64_t>(s.Int(c + 4));
  i.sha256 = s.Text(c + 5);
  i.png = s.Blob(c + 6);
  i.ok = s.Int(c + 7) != 0;
  i.reason = s.Text(c + 8);
  i.received_unix_ms = s.Int(c + 9);
  return i;
}

StatusOr<GroundReading> ReadReading(sqlite::Statement& s, int c) {
  GroundReading r;
  r.plan_sequence = static_cast<uint64_t>(s.Int(c));
  r.pose_index = static_cast<int>(s.Int(c + 1));
  const std::string row =
      "plan " + std::to_string(r.plan_sequence) + " pose " + std::to_string(r.pose_index);
  VGM_ASSIGN_OR_RETURN(r.q_commanded, ParseVector(s.Text(c + 2), "readings", row, "q_commanded"));
  VGM_ASSIGN_OR_RETURN(r.q_measured, ParseVector(s.Text(c + 3), "readings", row, "q_measured"));
  r.unix_ms = s.Int(c + 4);
  VGM_ASSIGN_OR_RETURN(r.approach, ParseSides(s.Text(c + 5), "readings", row));
  return r;
}

StatusOr<GroundPlan> ReadPlan(sqlite::Statement& s) {
  GroundPlan p;
  p.sequence = static_cast<uint64_t>(s.Int(0));
  p.sol = s.Int(1);
  p.plan_id = s.Text(2);
  p.kind = s.Text(3);
  p.proposal_id = s.Int(4);
  p.target_id = s.Int(5);
  p.approved_by = s.Text(6);
  p.reason = s.Text(7);
  p.signed_plan = s.Blob(8);
  const std::string state = s.Text(9);
  const std::optional<PlanState> parsed = ParsePlanState(state);
  if (!parsed) {
    return Damaged("plans", std::to_string(p.sequence), "state",
                   "'" + state + "' is not a plan state");
  }
  p.state = *parsed;
  p.rover_reason = s.Text(10);
  p.poses = static_cast<int>(s.Int(11));
  p.created_unix_ms = s.Int(12);
  return p;
}

StatusOr<StoredProposal> ReadProposal(sqlite::Statement& s) {
  StoredProposal p;
  p.id = s.Int(0);
  p.target_id = s.Int(1);
  p.algorithm = s.Text(2);
  p.model_id = s.Int(3);
  p.online_samples = static_cast<int>(s.Int(4));
  VGM_ASSIGN_OR_RETURN(p.q, ParseVector(s.Text(5), "proposals", std::to_string(p.id), "q"));
  p.predicted_residual_mm = s.Double(6);
  p.status = s.Text(7);
  p.note = s.Text(8);
  p.created_unix_ms = s.Int(9);
  VGM_ASSIGN_OR_RETURN(p.predicted, ParsePredicted(s.Text(10), std::to_string(p.id)));
  VGM_ASSIGN_OR_RETURN(p.approach, ParseSides(s.Text(11), "proposals", std::to_string(p.id)));
  return p;
}

GroundTarget ReadTarget(sqlite::Statement& s) {
  GroundTarget t;
  t.id = s.Int(0);
  t.name = s.Text(1);
  t.uv_left = {s.Double(2), s.Double(3)};
  t.uv_right = {s.Double(4), s.Double(5)};
  t.correlation_score = s.Double(6);
  t.designated_by = s.Text(7);
  t.image_plan = static_cast<uint64_t>(s.Int(8));
  t.image_pose = static_cast<int>(s.Int(9));
  t.p_Rover = {s.Double(10), s.Double(11), s.Double(12)};
  t.created_unix_ms = s.Int(13);
  return t;
}

StatusOr<StoredModel> ReadModel(sqlite::Statement& s) {
  StoredModel m;
  m.id = s.Int(0);
  m.algorithm = s.Text(1);
  m.sample_count = static_cast<int>(s.Int(2));
  m.last_sample_id = s.Int(3);
  const nlohmann::json files =
      nlohmann::json::parse(s.Text(4), nullptr, /*allow_exceptions=*/false);
  if (!files.is_object())
    return Damaged("models", std::to_string(m.id), "files", "not a JSON object");
  for (const auto& [name, content] : files.items()) {
    if (!content.is_string()) {
      return Damaged("models", std::to_string(m.id), "files",
                     "entry '" + name + "' is not a string");
    }
    m.files[name] = content.get<std::string>();
  }
  m.report_json = s.Text(5);
  m.residual_before = s.Double(6);
  m.residual_after = s.Double(7);
  m.residual_unit = s.Text(8);
  m.created_unix_ms = s.Int(9);
  return m;
}

StatusOr<StoredSample> ReadSample(sqlite::Statement& s) {
  StoredSample out;
  out.id = s.Int(0);
  out.plan_sequence = static_cast<uint64_t>(s.Int(1));
  out.pose_index = static_cast<int>(s.Int(2));
  out.target_id = s.Int(3);
  VGM_ASSIGN_OR_RETURN(out.sample.q,
                       ParseVector(s.Text(4), "samples", std::to_string(out.id), "q"));
  out.sample.uv_left = {s.Double(5), s.Double(6)};
  out.sample.uv_right = {s.Double(7), s.Double(8)};
  VGM_ASSIGN_OR_RETURN(out.sample.approach,
                       ParseSides(s.Text(9), "samples", std::to_string(out.id)));
  return out;
}

}  // namespace vgm::ground_rows
