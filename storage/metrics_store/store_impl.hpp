#pragma once
// MetricsStore's private state, shared by store.cpp (open, writes) and store_queries.cpp.

#include <memory>

#include "storage/metrics_store/sqlite.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::metrics_store {

struct MetricsStore::Impl {
  std::unique_ptr<sql::Connection> db;
  OpenOptions options;
};

}  // namespace dancerl::metrics_store
