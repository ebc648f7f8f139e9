// MPI plumbing shared by the farm's two schedulers (mpi_farm.cpp: a data set's chunks;
// mpi_run_farm.cpp: any oracle runs): error checks, non-blocking sends, polling receives.
// Internal to farm/; not installed as API.
#pragma once

#include <mpi.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace flextune::farm::detail {

inline void check(int rc, const char* call) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(rc, text, &length);
    throw std::runtime_error(std::string(call) + " failed: " + std::string(text, length));
  }
}

// A message on its way: MPI_Isend of a buffer kept alive here until it completes. A blocking
// MPI_Send over Open MPI's shared-memory transport (vader) spins until the receiver has
// taken the fragment, i.e. until its next poll: a busy or sleeping receiver made every send
// cost rank 0 milliseconds of CPU (perf: 28 % of rank 0's samples in mca_pml_ob1_send,
// 3.5–5 ms of CPU per chunk at P = 2, 0.1 ms over TCP; docs/scale-out.md).
class Outgoing {
 public:
  Outgoing() = default;
  Outgoing(const Outgoing&) = delete;
  Outgoing& operator=(const Outgoing&) = delete;
  ~Outgoing() {
    if (request_ != MPI_REQUEST_NULL) MPI_Wait(&request_, MPI_STATUS_IGNORE);
  }
  /// Completes the previous message (the receiver has answered it by then, so this does not
  /// wait in practice) and starts this one.
  void start(std::vector<char> bytes, int to, int tag) {
    complete();
    bytes_ = std::move(bytes);
    check(MPI_Isend(bytes_.data(), static_cast<int>(bytes_.size()), MPI_BYTE, to, tag,
                    MPI_COMM_WORLD, &request_),
          "MPI_Isend");
  }
  void complete() {
    if (request_ != MPI_REQUEST_NULL) check(MPI_Wait(&request_, MPI_STATUS_IGNORE), "MPI_Wait");
  }

 private:
  std::vector<char> bytes_;
  MPI_Request request_ = MPI_REQUEST_NULL;
};

// Waits for a message by polling with short sleeps: a blocking MPI_Recv spins, and would
// take a core from the oracle runs on this rank (rank 0 evaluates too) or on a shared node.
// The sleep doubles from 20 µs to `max_pause` while nothing comes: a message waits at most
// about that long, and a rank waiting long costs little.
inline MPI_Status wait_for_message(
    int source, std::chrono::microseconds max_pause = std::chrono::microseconds(1000)) {
  MPI_Status status;
  int flag = 0;
  std::chrono::microseconds pause(20);
  while (true) {
    check(MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status), "MPI_Iprobe");
    if (flag) return status;
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, max_pause);
  }
}

// CPU time of the calling thread (s): rank 0's scheduling cost without the time the
// thread was preempted, which on a busy machine dwarfs it.
inline double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

inline std::vector<char> receive(const MPI_Status& status) {
  int count = 0;
  check(MPI_Get_count(&status, MPI_BYTE, &count), "MPI_Get_count");
  std::vector<char> bytes(static_cast<std::size_t>(count));
  check(MPI_Recv(bytes.data(), count, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE),
        "MPI_Recv");
  return bytes;
}

}  // namespace flextune::farm::detail
