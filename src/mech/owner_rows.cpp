// Rows keyed by grain id sent to the owners of the grains (owner_rows.hpp).
#include "wetpack/mech/owner_rows.hpp"

#include <unordered_map>

namespace wetpack::mech {

RowBlock row_block(std::int64_t n, int rank, int size) {
  return {n * rank / size, n * (rank + 1) / size};
}

namespace {

int directory_rank(std::int64_t id, int size) {
  const std::int64_t r = id % size;
  return static_cast<int>(r < 0 ? r + size : r);
}

} // namespace

std::vector<int> owners_of(MPI_Comm comm, std::span<const std::int64_t> owned,
                           std::span<const std::int64_t> queried) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  // 1. Register the owned ids with their directory ranks.
  struct Entry {
    std::int64_t id;
    int rank;
  };
  std::vector<int> dest(owned.size());
  std::vector<Entry> entries(owned.size());
  for (std::size_t k = 0; k < owned.size(); ++k) {
    dest[k] = directory_rank(owned[k], size);
    entries[k] = {owned[k], rank};
  }
  const std::vector<Entry> registered =
      send_rows<Entry>(comm, dest, std::span<const Entry>(entries));
  std::unordered_map<std::int64_t, int> directory;
  directory.reserve(registered.size());
  for (const Entry& e : registered)
    directory.emplace(e.id, e.rank);
  // 2. Ask the directory ranks; each answers in the order of the questions it received.
  struct Question {
    std::int64_t id;
    int from;
    int slot; // index of the row in the asker's `queried` (fits: a block per rank)
  };
  std::vector<int> ask(queried.size());
  std::vector<Question> questions(queried.size());
  for (std::size_t k = 0; k < queried.size(); ++k) {
    ask[k] = directory_rank(queried[k], size);
    questions[k] = {queried[k], rank, static_cast<int>(k)};
  }
  const std::vector<Question> received =
      send_rows<Question>(comm, ask, std::span<const Question>(questions));
  struct Answer {
    int slot;
    int owner;
  };
  std::vector<int> back(received.size());
  std::vector<Answer> answers(received.size());
  for (std::size_t k = 0; k < received.size(); ++k) {
    const auto it = directory.find(received[k].id);
    back[k] = received[k].from;
    answers[k] = {received[k].slot, it == directory.end() ? -1 : it->second};
  }
  const std::vector<Answer> replies =
      send_rows<Answer>(comm, back, std::span<const Answer>(answers));
  std::vector<int> owner(queried.size(), -1);
  for (const Answer& a : replies)
    owner[static_cast<std::size_t>(a.slot)] = a.owner;
  return owner;
}

} // namespace wetpack::mech
