// Collective pass/fail checks: one reduction for the verdict, one broadcast for the message.
#include "wetpack/core/collective.hpp"

#include <stdexcept>
#include <string>

namespace wetpack {

bool all_ok(MPI_Comm comm, bool local_ok) {
  int ok = local_ok ? 1 : 0, global_ok = 0;
  MPI_Allreduce(&ok, &global_ok, 1, MPI_INT, MPI_MIN, comm);
  return global_ok == 1;
}

std::string collective_failure(MPI_Comm comm, bool local_ok, const std::string& message) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int failing = local_ok ? size : rank, first = size;
  MPI_Allreduce(&failing, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size)
    return {};
  // Broadcast the failing rank's message so every rank reports the same text.
  int length = static_cast<int>(message.size());
  MPI_Bcast(&length, 1, MPI_INT, first, comm);
  std::string text(static_cast<std::size_t>(length), '\0');
  if (rank == first)
    text = message;
  MPI_Bcast(text.data(), length, MPI_CHAR, first, comm);
  return text.empty() ? std::string("failure on rank ") + std::to_string(first) : text;
}

void require_collective(MPI_Comm comm, bool local_ok, const std::string& message) {
  std::string text = collective_failure(comm, local_ok, message);
  if (!text.empty())
    throw InputError(text);
}

std::vector<std::vector<char>> exchange_bytes(MPI_Comm comm,
                                              const std::vector<std::vector<char>>& out) {
  int size = 1;
  MPI_Comm_size(comm, &size);
  if (out.size() != static_cast<std::size_t>(size))
    throw std::logic_error("exchange_bytes needs one buffer per rank");
  std::vector<int> send_count(size), recv_count(size), send_displ(size, 0), recv_displ(size, 0);
  std::vector<char> send;
  for (int q = 0; q < size; ++q) {
    send_count[q] = static_cast<int>(out[q].size());
    send_displ[q] = static_cast<int>(send.size());
    send.insert(send.end(), out[q].begin(), out[q].end());
  }
  MPI_Alltoall(send_count.data(), 1, MPI_INT, recv_count.data(), 1, MPI_INT, comm);
  int total = 0;
  for (int q = 0; q < size; ++q) {
    recv_displ[q] = total;
    total += recv_count[q];
  }
  std::vector<char> recv(static_cast<std::size_t>(total));
  MPI_Alltoallv(send.data(), send_count.data(), send_displ.data(), MPI_BYTE, recv.data(),
                recv_count.data(), recv_displ.data(), MPI_BYTE, comm);
  std::vector<std::vector<char>> in(static_cast<std::size_t>(size));
  for (int q = 0; q < size; ++q)
    in[q].assign(recv.begin() + recv_displ[q], recv.begin() + recv_displ[q] + recv_count[q]);
  return in;
}

} // namespace wetpack
