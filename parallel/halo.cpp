#include "parallel/halo.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

namespace sphfem::parallel {

Halo::Halo(const std::vector<std::int64_t>& offset, const std::vector<std::int32_t>& index,
           const std::vector<int>& owner, int me)
    : owner_(owner)
{
  const std::size_t n = owner.size();
  if (offset.size() != n + 1)
    throw std::invalid_argument(fmt::format("Halo: {} rows for {} nodes", offset.empty() ? 0 : offset.size() - 1, n));
  // recv[r]: nodes of rank r in my owned rows; send[r]: my nodes in rank r's owned rows.
  std::map<int, std::vector<std::int32_t>> recv, send;
  for (std::size_t a = 0; a < n; ++a) {
    const int ra = owner[a];
    bool halo_neighbour = false;
    for (std::int64_t k = offset[a]; k < offset[a + 1]; ++k) {
      const std::int32_t b = index[k];
      const int rb = owner[b];
      if (rb == ra) continue;
      if (ra == me) recv[rb].push_back(b), halo_neighbour = true;
      if (rb == me) send[ra].push_back(b);
    }
    if (ra == me) (halo_neighbour ? boundary_ : interior_).push_back(static_cast<std::int32_t>(a));
    if (ra == me) owned_.push_back(static_cast<std::int32_t>(a));
  }
  auto unique_sorted = [](std::vector<std::int32_t>& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  };
  std::map<int, Peer> peers;
  for (auto& [r, ids] : recv) unique_sorted(ids), peers[r].rank = r, peers[r].recv = std::move(ids);
  for (auto& [r, ids] : send) unique_sorted(ids), peers[r].rank = r, peers[r].send = std::move(ids);
  for (auto& [r, p] : peers) peers_.push_back(std::move(p));
#ifndef SPHFEM_HAVE_MPI
  if (!peers_.empty()) throw std::runtime_error("Halo: neighbours on other ranks in a build without MPI");
#endif
}

Halo::~Halo()
{
  // An exchange still in flight (an exception between start and finish) is completed before its
  // buffers go.
  if (in_flight_) finish();
}

std::size_t Halo::received_nodes() const
{
  std::size_t s = 0;
  for (const auto& p : peers_) s += p.recv.size();
  return s;
}

std::size_t Halo::sent_nodes() const
{
  std::size_t s = 0;
  for (const auto& p : peers_) s += p.send.size();
  return s;
}

void Halo::start_bytes(void* field, std::size_t bytes)
{
  if (in_flight_) throw std::logic_error("Halo::start: the previous exchange is not finished");
  field_ = static_cast<unsigned char*>(field);
  bytes_ = bytes;
  if (peers_.empty()) return;
#ifdef SPHFEM_HAVE_MPI
  send_buf_.resize(sent_nodes() * bytes);
  recv_buf_.resize(received_nodes() * bytes);
  requests_.resize(2 * peers_.size());
  std::size_t so = 0, ro = 0;
  int q = 0;
  constexpr int tag = 14;  // one exchange in flight at a time: MPI's pairwise order keeps fields apart
  for (const auto& p : peers_) {
    MPI_Irecv(recv_buf_.data() + ro, static_cast<int>(p.recv.size() * bytes), MPI_BYTE, p.rank, tag, comm(),
              &requests_[q++]);
    ro += p.recv.size() * bytes;
  }
  for (const auto& p : peers_) {
    unsigned char* out = send_buf_.data() + so;
    for (std::size_t i = 0; i < p.send.size(); ++i)
      std::memcpy(out + i * bytes, field_ + static_cast<std::size_t>(p.send[i]) * bytes, bytes);
    MPI_Isend(out, static_cast<int>(p.send.size() * bytes), MPI_BYTE, p.rank, tag, comm(), &requests_[q++]);
    so += p.send.size() * bytes;
  }
  in_flight_ = true;
#endif
}

void Halo::finish()
{
  if (!in_flight_) return;
  in_flight_ = false;
#ifdef SPHFEM_HAVE_MPI
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  std::size_t ro = 0;
  for (const auto& p : peers_) {
    const unsigned char* in = recv_buf_.data() + ro;
    for (std::size_t i = 0; i < p.recv.size(); ++i)
      std::memcpy(field_ + static_cast<std::size_t>(p.recv[i]) * bytes_, in + i * bytes_, bytes_);
    ro += p.recv.size() * bytes_;
  }
#endif
}

}  // namespace sphfem::parallel
