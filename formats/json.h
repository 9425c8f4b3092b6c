#pragma once
// The JSON writer of every file and report the formats and studies libraries write: nlohmann's,
// with keys in insertion order. Internal (nlohmann is a private dependency): public functions
// return the dumped text.

#include <cmath>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

namespace wcs::formats {

using Json = nlohmann::ordered_json;

/// A double as a JSON value: the number when finite, null otherwise (JSON has no inf/nan).
inline Json JsonValue(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

/// A matrix as a JSON array of rows, non-finite entries null.
template <typename Matrix>
Json JsonMatrix(const Matrix& M) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < M.cols(); ++c) row.push_back(JsonValue(M(r, c)));
    rows.push_back(std::move(row));
  }
  return rows;
}

/// A vector of doubles as a JSON array, non-finite entries null.
template <typename Vector>
Json JsonArray(const Vector& v) {
  Json a = Json::array();
  for (const auto& x : v) a.push_back(JsonValue(x));
  return a;
}

}  // namespace wcs::formats
