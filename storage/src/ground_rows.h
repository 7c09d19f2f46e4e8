// ground.db's schema and the codecs between its rows and the records, shared by the
// repositories (storage/src only: SQLite stays out of the public headers).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "sqlite_util.h"
#include "vgm/storage/ground_records.h"

namespace vgm::ground_rows {

// Each migration takes the schema from version i to i + 1; a database records its version in
// PRAGMA user_version. Never edit a released migration: add the next one.
const std::vector<std::string>& Migrations();

std::string FormatVector(const Eigen::VectorXd& q);
// A damaged row is an error naming the table, the row and the column, never an exception.
// `row` names the row by its key ("7", "plan 3 pose 2").
Status Damaged(const std::string& table, const std::string& row, const std::string& column,
               const std::string& what);
StatusOr<Eigen::VectorXd> ParseVector(const std::string& text, const std::string& table,
                                      const std::string& row, const std::string& column);
bool IsUniqueViolation(const Status& status);
// A proposal's prediction as 22 numbers: p (3), its covariance (9, row-major), then per camera
// the pixel (2) and its covariance (uu, uv, vv); empty when there is none.
std::string FormatPredicted(const std::optional<PredictedFiducial>& predicted);
StatusOr<std::optional<PredictedFiducial>> ParsePredicted(const std::string& text,
                                                          const std::string& row);

inline constexpr char kImageColumns[] =
    "id, plan_sequence, pose_index, camera, cursor, sha256, png, ok, reason, received_unix_ms";
inline constexpr char kPlanColumns[] =
    "sequence, sol, plan_id, kind, proposal_id, target_id, approved_by, reason, signed_plan, "
    "state, rover_reason, poses, created_unix_ms";
inline constexpr char kProposalColumns[] =
    "id, target_id, algorithm, model_id, online_samples, q, predicted_residual_mm, status, note, "
    "created_unix_ms, predicted, approach";
inline constexpr char kTargetColumns[] =
    "id, name, ul, vl, ur, vr, correlation_score, designated_by, image_plan, image_pose, x, y, z, "
    "created_unix_ms";
inline constexpr char kModelColumns[] =
    "id, algorithm, sample_count, last_sample_id, files, report, residual_before, residual_after, "
    "residual_unit, created_unix_ms";
inline constexpr char kSampleColumns[] =
    "id, plan_sequence, pose_index, target_id, q, ul, vl, ur, vr, approach";
inline constexpr char kReadingColumns[] =
    "plan_sequence, pose_index, q_commanded, q_measured, unix_ms, approach";

// Each reads the columns above, in order, from the statement's current row (c: the first).
GroundImage ReadImage(sqlite::Statement& s, int c = 0);
StatusOr<GroundPlan> ReadPlan(sqlite::Statement& s);
StatusOr<StoredProposal> ReadProposal(sqlite::Statement& s);
GroundTarget ReadTarget(sqlite::Statement& s);
StatusOr<StoredModel> ReadModel(sqlite::Statement& s);
StatusOr<StoredSample> ReadSample(sqlite::Statement& s);
StatusOr<GroundReading> ReadReading(sqlite::Statement& s, int c = 0);

}  // namespace vgm::ground_rows
