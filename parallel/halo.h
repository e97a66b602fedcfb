// The halo of one rank's rows over fixed neighbour rows (issue 14 item 2): which owned rows need
// values of nodes another rank owns, and the exchange of one per-node field each step.
//
// The TL-SPH solid's reference neighbour rows never change (Sec. 4 of the paper: the total-Lagrangian
// kernel gradients live on the reference configuration), so the halo is built once: the halo of rank
// r is the set of non-owned b in the rows of r's owned a; rank r receives b's value from owner(b).
// What rank s sends to rank r is read from r's rows (every rank holds the rows and the partition), so
// no handshake and no symmetry of the rows is assumed. Lists are in increasing node id on both sides,
// so a message is a plain packed array in an order both ranks know.
//
// Each field is exchanged with point-to-point MPI_Irecv / MPI_Isend to the neighbouring ranks only
// (start() posts them, finish() waits and unpacks), so a solver overlaps the exchange with its
// interior rows (rows without a halo neighbour): start; interior rows; finish; boundary rows.
// Values move as bytes: the field's element type T must be plain data (Eigen fixed-size matrices of
// doubles are), the same type on every rank.
//
// Without MPI (or one rank) the halo is empty, every owned row interior, and start/finish do nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "parallel/mpi_env.h"

namespace sphfem::parallel {

class Halo {
 public:
  /// `offset` / `index`: the neighbour rows of every node (CSR, offset.size() == n + 1); `owner`:
  /// the rank of every node (Partition::node_owner); `me`: this rank.
  Halo(const std::vector<std::int64_t>& offset, const std::vector<std::int32_t>& index, const std::vector<int>& owner,
       int me);
  Halo(const Halo&) = delete;
  Halo& operator=(const Halo&) = delete;
  ~Halo();

  const std::vector<std::int32_t>& owned() const { return owned_; }        ///< increasing ids
  const std::vector<std::int32_t>& interior() const { return interior_; }  ///< owned rows, all neighbours owned
  const std::vector<std::int32_t>& boundary() const { return boundary_; }  ///< owned rows with a halo neighbour
  const std::vector<int>& owner() const { return owner_; }
  /// Nodes received (the halo) and sent (owned nodes in other ranks' rows, counted per destination).
  std::size_t received_nodes() const;
  std::size_t sent_nodes() const;
  /// Ranks this one exchanges with.
  std::size_t peers() const { return peers_.size(); }

  /// Packs the owned values of `field` (one T per node id, all n) other ranks need and posts the
  /// receives of the halo values and the sends. Master thread only (MPI_THREAD_FUNNELED).
  template <class T>
  void start(T* field)
  {
    start_bytes(field, sizeof(T));
  }
  /// Waits for the exchange start() posted and writes the halo values into its field.
  void finish();

 private:
  void start_bytes(void* field, std::size_t bytes);
  struct Peer {
    int rank = 0;
    std::vector<std::int32_t> send, recv;  ///< node ids, increasing
  };
  std::vector<int> owner_;
  std::vector<std::int32_t> owned_, interior_, boundary_;
  std::vector<Peer> peers_;
  std::vector<unsigned char> send_buf_, recv_buf_;
  unsigned char* field_ = nullptr;
  std::size_t bytes_ = 0;
  bool in_flight_ = false;
#ifdef SPHFEM_HAVE_MPI
  std::vector<MPI_Request> requests_;
#endif
};

}  // namespace sphfem::parallel
