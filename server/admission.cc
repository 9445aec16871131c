#include "server/admission.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cellpath::server {
namespace {

constexpr double kMiB = 1024.0 * 1024.0;

}  // namespace

Admission::Admission(const AdmissionLimits& limits, std::function<void(bool)> on_saturation)
    : limits_(limits), on_saturation_(std::move(on_saturation)) {}

Admission::Ticket& Admission::Ticket::operator=(Ticket&& other) noexcept {
  if (this != &other) {
    Release();
    admission_ = std::exchange(other.admission_, nullptr);
    client_ = std::move(other.client_);
    order_ = other.order_;
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

absl::Status Admission::Ticket::Grow(std::int64_t bytes) {
  if (admission_ == nullptr) return absl::OkStatus();
  return admission_->Grow(this, bytes);
}

void Admission::Ticket::Release() {
  if (admission_ != nullptr) admission_->Release(this);
  admission_ = nullptr;
}

bool Admission::SaturatedLocked() const {
  return calls_ >= limits_.max_calls || bytes_ >= limits_.max_memory_bytes;
}

void Admission::Notify(bool was, bool now) {
  if (was == now || !on_saturation_) return;
  const std::lock_guard lock(notify_mutex_);
  // Re-read: a later change may have happened in between; report the state as it is.
  on_saturation_(saturated());
}

absl::StatusOr<Admission::Ticket> Admission::Admit(const std::string& client, std::size_t bytes) {
  bool was, now;
  Ticket ticket;
  {
    const std::lock_guard lock(mutex_);
    if (calls_ >= limits_.max_calls) {
      return absl::ResourceExhaustedError(
          absl::StrCat("the server is busy: ", calls_, " calls are in flight, its limit (",
                       limits_.max_calls, ", cellpathd --max-calls); retry later"));
    }
    int& from_client = per_client_[client];
    if (from_client >= limits_.max_calls_per_client) {
      return absl::ResourceExhaustedError(absl::StrCat(
          "this client address has ", from_client, " calls in flight, its limit (",
          limits_.max_calls_per_client, ", cellpathd --max-calls-per-client); retry later"));
    }
    if (bytes_ + bytes > limits_.max_memory_bytes) {
      if (from_client == 0) per_client_.erase(client);
      if (bytes > limits_.max_memory_bytes) {  // never fits: no "retry later"
        return absl::ResourceExhaustedError(absl::StrFormat(
            "this request needs %.1f MiB, more than the server's whole memory budget for calls "
            "(%.0f MiB, cellpathd --max-call-memory-mb)",
            static_cast<double>(bytes) / kMiB,
            static_cast<double>(limits_.max_memory_bytes) / kMiB));
      }
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the server is busy: the calls in flight hold %.0f MiB and this request %.1f MiB, "
          "more than its memory budget (%.0f MiB, cellpathd --max-call-memory-mb); retry later",
          static_cast<double>(bytes_) / kMiB, static_cast<double>(bytes) / kMiB,
          static_cast<double>(limits_.max_memory_bytes) / kMiB));
    }
    was = SaturatedLocked();
    ++from_client;
    ++calls_;
    bytes_ += bytes;
    ticket.admission_ = this;
    ticket.client_ = client;
    ticket.order_ = next_order_++;
    ticket.bytes_ = bytes;
    now = SaturatedLocked();
  }
  Notify(was, now);
  return ticket;
}

absl::Status Admission::Grow(Ticket* ticket, std::int64_t bytes) {
  bool was, now;
  {
    const std::lock_guard lock(mutex_);
    if (bytes > 0 && ticket->bytes_ + static_cast<std::size_t>(bytes) > limits_.max_memory_bytes) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "this request needs %.1f MiB, more than the server's whole memory budget for calls "
          "(%.0f MiB, cellpathd --max-call-memory-mb)",
          static_cast<double>(ticket->bytes_ + static_cast<std::size_t>(bytes)) / kMiB,
          static_cast<double>(limits_.max_memory_bytes) / kMiB));
    }
    if (bytes > 0 && bytes_ + static_cast<std::size_t>(bytes) > limits_.max_memory_bytes) {
      return absl::ResourceExhaustedError(absl::StrFormat(
          "the server is busy: the calls in flight hold %.0f MiB, and this one needs %.1f MiB "
          "more than its memory budget allows (%.0f MiB, cellpathd --max-call-memory-mb); "
          "retry later",
          static_cast<double>(bytes_) / kMiB, static_cast<double>(bytes) / kMiB,
          static_cast<double>(limits_.max_memory_bytes) / kMiB));
    }
    was = SaturatedLocked();
    const std::int64_t change = std::max(bytes, -static_cast<std::int64_t>(ticket->bytes_));
    bytes_ = static_cast<std::size_t>(static_cast<std::int64_t>(bytes_) + change);
    ticket->bytes_ = static_cast<std::size_t>(static_cast<std::int64_t>(ticket->bytes_) + change);
    now = SaturatedLocked();
  }
  Notify(was, now);
  return absl::OkStatus();
}

void Admission::Release(Ticket* ticket) {
  bool was, now;
  {
    const std::lock_guard lock(mutex_);
    was = SaturatedLocked();
    --calls_;
    bytes_ -= ticket->bytes_;
    ticket->bytes_ = 0;
    auto it = per_client_.find(ticket->client_);
    if (it != per_client_.end() && --it->second <= 0) per_client_.erase(it);
    now = SaturatedLocked();
  }
  Notify(was, now);
}

int Admission::calls() const {
  const std::lock_guard lock(mutex_);
  return calls_;
}

std::size_t Admission::memory_bytes() const {
  const std::lock_guard lock(mutex_);
  return bytes_;
}

bool Admission::saturated() const {
  const std::lock_guard lock(mutex_);
  return SaturatedLocked();
}

std::string ClientAddress(const std::string& peer) {
  if (peer.rfind("ipv4:", 0) == 0 || peer.rfind("ipv6:", 0) == 0) {
    const std::size_t colon = peer.rfind(':');
    if (colon > 5) return peer.substr(0, colon);
  }
  return peer;
}

}  // namespace cellpath::server
