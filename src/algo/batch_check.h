// The one boundary check of a batch, shared by every learner: each field has batch_size rows
// of its width, every value is finite, and terminals are 0 or 1. Done once per update, outside
// the kernels, so a bad batch is an error that names the field, row and column.
#pragma once
#include <cmath>
#include <cstddef>
#include <span>
#include <string>

#include "algo/learner.h"
#include "core/error.h"

namespace edac::algo {

template <class T>
void check_batch_field(std::span<const T> field, int rows, int width, const char* name) {
  const std::size_t expected = static_cast<std::size_t>(rows) * width;
  if (field.size() != expected)
    throw Error(std::string("batch ") + name + " has " + std::to_string(field.size()) + " values, expected " +
                std::to_string(expected) + " (batch_size " + std::to_string(rows) + " × " + std::to_string(width) + ")");
  for (std::size_t i = 0; i < field.size(); ++i)
    if (!std::isfinite(static_cast<double>(field[i])))
      throw Error(std::string("non-finite value in batch ") + name + " at row " + std::to_string(i / width) +
                  ", column " + std::to_string(i % width));
}

// Observations and actions only (behaviour cloning), or the whole transition.
enum class BatchUse { state_action, transition };

template <class T>
void check_batch(const Batch<T>& batch, int rows, int obs_dim, int act_dim, BatchUse use = BatchUse::transition) {
  check_batch_field(batch.observations, rows, obs_dim, "observations");
  check_batch_field(batch.actions, rows, act_dim, "actions");
  if (use == BatchUse::state_action) return;
  check_batch_field(batch.rewards, rows, 1, "rewards");
  check_batch_field(batch.next_observations, rows, obs_dim, "next_observations");
  check_batch_field(batch.terminals, rows, 1, "terminals");
  for (int b = 0; b < rows; ++b)
    if (batch.terminals[b] != T(0) && batch.terminals[b] != T(1))
      throw Error("batch terminals must be 0 or 1; row " + std::to_string(b) + " has " +
                  std::to_string(static_cast<double>(batch.terminals[b])));
}

}  // namespace edac::algo
