#include "selfplay/window.h"

#include <algorithm>

#include "selfplay/config.h"
#include "selfplay/state_bytes.h"

namespace selfplay {

TupleWindow::TupleWindow(int capacity, const envs::Env& env) : capacity_(capacity) {
  if (capacity < 1) throw Error("TupleWindow: capacity " + std::to_string(capacity) + " must be at least 1");
  tuples_.reserve(2 * static_cast<std::size_t>(capacity));
  for (int i = 0; i < 2 * capacity; ++i) tuples_.push_back(env.make_observation());
}

int TupleWindow::push(const envs::Observation& s0, const envs::Observation& sT) {
  const int slot = head_;
  tuples_[index(slot, 0)] = s0;
  tuples_[index(slot, 1)] = sT;
  head_ = (head_ + 1) % capacity_;
  count_ = std::min(count_ + 1, capacity_);
  return slot;
}

std::string TupleWindow::save_state() const {
  ByteWriter w;
  w.put<std::int32_t>(count_);
  for (int i = 0; i < count_; ++i) {
    for (int j = 0; j < 2; ++j) {
      const envs::Observation& o = at(slot_of(i), j);
      if (o.kind() == envs::ObsKind::Dense) {
        w.put_span(o.values().data(), o.values().size());
      } else {
        w.put_span(o.indices().data(), o.indices().size());
      }
    }
  }
  return w.take();
}

namespace {

// One observation of the window's section into `o`, whose kind and size it must fit.
void read_window_observation(ByteReader& r, envs::Observation& o, std::vector<double>& dense,
                             std::vector<std::int32_t>& sparse) {
  if (o.kind() == envs::ObsKind::Dense) {
    r.get_vector(dense);
    if (dense.size() != o.values().size()) r.fail("an observation has the wrong size");
    std::copy(dense.begin(), dense.end(), o.values().begin());
    return;
  }
  r.get_vector(sparse);
  if (sparse.size() > o.index_storage().size()) r.fail("an observation has too many ones");
  for (std::size_t k = 0; k < sparse.size(); ++k) {
    if (sparse[k] < 0 || sparse[k] >= o.dim() || (k > 0 && sparse[k] <= sparse[k - 1])) {
      r.fail("an observation's indices are not sorted positions");
    }
  }
  std::copy(sparse.begin(), sparse.end(), o.index_storage().begin());
  o.set_nnz(static_cast<int>(sparse.size()));
}

}  // namespace

void TupleWindow::load_state(const std::string& bytes, const std::string& section) {
  ByteReader r(bytes, section);
  const int count = r.get<std::int32_t>();
  if (count < 0 || count > capacity_) r.fail("more tuples than the window holds");
  // Read into copies, so that a refused section leaves the window as it was.
  std::vector<envs::Observation> tuples = tuples_;
  std::vector<double> dense;
  std::vector<std::int32_t> sparse;
  for (int i = 0; i < 2 * count; ++i) read_window_observation(r, tuples[static_cast<std::size_t>(i)], dense, sparse);
  r.finish();
  tuples_ = std::move(tuples);
  count_ = count;
  head_ = capacity_ > 0 ? count % capacity_ : 0;
}

}  // namespace selfplay
