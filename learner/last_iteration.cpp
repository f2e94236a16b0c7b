#include "learner/last_iteration.hpp"

#include <cstring>
#include <span>

#include "core/common/binary_io.hpp"
#include "idl/rlPubSubTypes.h"

namespace dancerl::learner {

std::string last_iteration_path(const std::string& state_path) {
  return state_path + ".last_iteration";
}

void save_last_iteration(const std::string& state_path, msg::Iteration& it) {
  msg::IterationPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&it)());
  if (!type.serialize(&it, &payload)) return;
  (void)write_file_atomic(last_iteration_path(state_path),
                          std::as_bytes(std::span(payload.data, payload.length)));
}

std::optional<msg::Iteration> load_last_iteration(const std::string& state_path,
                                                  const std::string& run, uint32_t next_version) {
  const auto bytes = read_file_bytes(last_iteration_path(state_path));
  if (!bytes || bytes->empty()) return std::nullopt;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes->size()));
  std::memcpy(payload.data, bytes->data(), bytes->size());
  payload.length = static_cast<uint32_t>(bytes->size());
  msg::IterationPubSubType type;
  msg::Iteration it;
  if (!type.deserialize(&payload, &it) || it.run_id() != run || it.version() + 1 != next_version)
    return std::nullopt;
  return it;
}

}  // namespace dancerl::learner
