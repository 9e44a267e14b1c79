#include "nn/module.h"

#include <map>
#include <mutex>
#include <set>
#include <typeinfo>
#include <vector>

namespace nn {

template <typename T>
void BasicModule<T>::check_new_name(const std::string& name) const {
  if (name.empty()) throw Error("register: a parameter or module name must not be empty");
  if (name.find('.') != std::string::npos) {
    throw Error("register: name '" + name + "' contains '.', which separates path components");
  }
  for (const auto& [n, p] : params_) {
    if (n == name) throw Error("register: name '" + name + "' is already a parameter of this module");
  }
  for (const auto& [n, m] : children_) {
    if (n == name) throw Error("register: name '" + name + "' is already a submodule of this module");
  }
  for (const auto& [n, b] : buffers_) {
    if (n == name) throw Error("register: name '" + name + "' is already a buffer of this module");
  }
}

template <typename T>
typename BasicModule<T>::Tensor& BasicModule<T>::register_buffer(const std::string& name, Tensor tensor) {
  check_new_name(name);
  if (!tensor.defined()) throw Error("register_buffer: '" + name + "' is an undefined tensor");
  if (!tensor.is_leaf()) {
    throw Error("register_buffer: '" + name + "' must be a leaf tensor, not the result of " +
                std::string(tensor.op_name()));
  }
  tensor.set_requires_grad(false);
  buffers_.emplace_back(name, std::move(tensor));
  return buffers_.back().second;
}

template <typename T>
typename BasicModule<T>::Tensor& BasicModule<T>::register_parameter(const std::string& name, Tensor tensor,
                                                                    bool requires_grad) {
  check_new_name(name);
  if (!tensor.defined()) throw Error("register_parameter: '" + name + "' is an undefined tensor");
  if (!tensor.is_leaf()) {
    throw Error("register_parameter: '" + name + "' must be a leaf tensor, not the result of " +
                std::string(tensor.op_name()));
  }
  tensor.set_requires_grad(requires_grad);
  params_.emplace_back(name, std::move(tensor));
  return params_.back().second;
}

template <typename T>
void BasicModule<T>::collect(const std::string& prefix, bool params, bool buffers,
                             std::vector<std::pair<std::string, Tensor>>& out) const {
  if (params) {
    for (const auto& [n, p] : params_) out.emplace_back(prefix + n, p);
  }
  if (buffers) {
    for (const auto& [n, b] : buffers_) out.emplace_back(prefix + n, b);
  }
  for (const auto& [n, m] : children_) m->collect(prefix + n + ".", params, buffers, out);
}

template <typename T>
std::vector<std::pair<std::string, typename BasicModule<T>::Tensor>> BasicModule<T>::named_parameters() const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect("", true, false, out);
  return out;
}

template <typename T>
std::vector<std::pair<std::string, typename BasicModule<T>::Tensor>> BasicModule<T>::named_buffers() const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect("", false, true, out);
  return out;
}

template <typename T>
std::vector<std::pair<std::string, typename BasicModule<T>::Tensor>> BasicModule<T>::state_dict() const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect("", true, true, out);
  return out;
}

template <typename T>
typename BasicModule<T>::Tensor& BasicModule<T>::buffer(const std::string& path) {
  if (const Tensor* b = find(path, true)) return const_cast<Tensor&>(*b);
  std::string known;
  for (const auto& [n, b] : named_buffers()) known += (known.empty() ? "" : ", ") + n;
  throw Error("buffer: no buffer named '" + path + "' (known: " + known + ")");
}

template <typename T>
std::vector<typename BasicModule<T>::Tensor> BasicModule<T>::parameters() const {
  std::vector<Tensor> out;
  for (auto& [n, p] : named_parameters()) out.push_back(p);
  return out;
}

template <typename T>
typename BasicModule<T>::Tensor& BasicModule<T>::parameter(const std::string& path) {
  return const_cast<Tensor&>(static_cast<const BasicModule&>(*this).parameter(path));
}

template <typename T>
const typename BasicModule<T>::Tensor* BasicModule<T>::find(const std::string& path, bool buffers) const {
  const auto dot = path.find('.');
  if (dot == std::string::npos) {
    for (const auto& [n, p] : buffers ? buffers_ : params_) {
      if (n == path) return &p;
    }
    return nullptr;
  }
  const std::string head = path.substr(0, dot);
  for (const auto& [n, m] : children_) {
    if (n == head) return m->find(path.substr(dot + 1), buffers);
  }
  return nullptr;
}

template <typename T>
const typename BasicModule<T>::Tensor& BasicModule<T>::parameter(const std::string& path) const {
  if (const Tensor* p = find(path)) return *p;
  std::string known;
  for (const auto& [n, p] : named_parameters()) known += (known.empty() ? "" : ", ") + n;
  throw Error("parameter: no parameter named '" + path + "' (known: " + known + ")");
}

template <typename T>
void BasicModule<T>::zero_grad() {
  for (auto& [n, p] : params_) p.zero_grad();
  for (auto& [n, m] : children_) m->zero_grad();
}

template <typename T>
void BasicModule<T>::train(bool on) {
  training_ = on;
  for (auto& [n, m] : children_) m->train(on);
}

// Note [moving modules]
// A child registered by reference is usually a member: moving the parent
// (a derived class's implicit move constructor) first runs this base move
// constructor, then move-constructs the members at their new addresses. The
// base cannot see those addresses, so it leaves a relocation record {old
// parent, new parent}; each member's own move constructor, which runs next,
// finds the record whose new parent lists the member's old address as a
// child and points that entry at itself. Children that are not members are
// not moved (heap objects, external modules) and keep their address, which
// stays correct. A record lives until either parent is destroyed; the list is
// global (with a mutex), so a module destroyed on another thread still
// removes its records.
namespace {

struct Relocation {
  const void* old_parent;
  void* new_parent;
};

std::mutex& relocation_mutex() {
  static std::mutex m;
  return m;
}

std::vector<Relocation>& relocations() {
  static std::vector<Relocation> r;
  return r;
}

}  // namespace

// Not noexcept: recording the relocation allocates (see module.h).
template <typename T>
BasicModule<T>::BasicModule(BasicModule&& other)  // NOLINT(performance-noexcept-move-constructor)
    : params_(std::move(other.params_)),
      buffers_(std::move(other.buffers_)),
      children_(std::move(other.children_)),
      training_(other.training_) {
  other.params_.clear();
  other.buffers_.clear();
  other.children_.clear();
  const std::lock_guard<std::mutex> lock(relocation_mutex());
  // If this module is a member of a parent being moved, rebase the parent's entry.
  for (auto it = relocations().rbegin(); it != relocations().rend(); ++it) {
    auto* parent = static_cast<BasicModule*>(it->new_parent);
    bool found = false;
    for (auto& [n, m] : parent->children_) {
      if (m == &other) {
        m = this;
        found = true;
      }
    }
    if (found) break;
  }
  if (!children_.empty()) relocations().push_back(Relocation{&other, this});
}

template <typename T>
BasicModule<T>::~BasicModule() {
  const std::lock_guard<std::mutex> lock(relocation_mutex());
  auto& r = relocations();
  if (r.empty()) return;
  std::erase_if(r, [this](const Relocation& x) { return x.old_parent == this || x.new_parent == this; });
}

template <typename T>
std::unique_ptr<BasicModule<T>> BasicModule<T>::clone() const {
  return to<T>();
}

template <typename T>
std::unique_ptr<BasicModule<float>> BasicModule<T>::to_float() const {
  throw Error(std::string("clone/to: module type ") + typeid(*this).name() +
              " does not implement to_float(); derive it from nn::Cloneable (Note [cloneable user modules] in "
              "nn/module.h), override to_float() and to_double(), or build the module and nn::copy_state into it");
}

template <typename T>
std::unique_ptr<BasicModule<double>> BasicModule<T>::to_double() const {
  throw Error(std::string("clone/to: module type ") + typeid(*this).name() +
              " does not implement to_double(); derive it from nn::Cloneable (Note [cloneable user modules] in "
              "nn/module.h), override to_float() and to_double(), or build the module and nn::copy_state into it");
}

template <typename T, typename U>
void copy_state(const BasicModule<T>& from, BasicModule<U>& to) {
  std::map<std::string, autograd::BasicTensor<T>> source;
  for (const auto& [name, t] : from.state_dict()) source.emplace(name, t);
  auto target = to.state_dict();
  std::set<std::string> target_names;
  std::string missing, unexpected;
  for (const auto& [name, t] : target) {
    target_names.insert(name);
    if (source.count(name) == 0) missing += (missing.empty() ? "" : ", ") + name;
  }
  for (const auto& [name, t] : source) {
    if (target_names.count(name) == 0) unexpected += (unexpected.empty() ? "" : ", ") + name;
  }
  if (!missing.empty() || !unexpected.empty()) {
    std::string msg = "copy_state: the modules' state names differ";
    if (!missing.empty()) msg += "; missing in the source: " + missing;
    if (!unexpected.empty()) msg += "; not in the target: " + unexpected;
    throw Error(msg);
  }
  for (const auto& [name, t] : target) {
    const auto& s = source.at(name);
    if (s.rows() != t.rows() || s.cols() != t.cols()) {
      throw Error("copy_state: '" + name + "' is " + autograd::shape_str(s.rows(), s.cols()) + " in the source but " +
                  autograd::shape_str(t.rows(), t.cols()) + " in the target");
    }
  }
  for (auto& [name, t] : target) t.value() = source.at(name).value().template cast<U>();
}

template <typename T>
void BasicModule<T>::set_extra_state(const std::string& state) {
  if (!state.empty()) {
    throw Error(std::string("set_extra_state: module type ") + typeid(*this).name() +
                " has no extra state, but was given " + std::to_string(state.size()) + " bytes");
  }
}

template class BasicModule<float>;
template class BasicModule<double>;

namespace detail {

namespace {

// copy_into_twin's walk: `to`'s mode and extra state, then its children's.
template <typename T, typename U>
void copy_modes_and_extra_state(const BasicModule<T>& from, BasicModule<U>& to, const std::string& path) {
  to.train(from.is_training());  // recursive; each child is set again below
  to.set_extra_state(from.get_extra_state());
  const auto& a = from.children();
  const auto& b = to.children();
  auto names = [](const auto& children) {
    std::string out;
    for (const auto& [name, m] : children) out += (out.empty() ? "" : ", ") + name;
    return out;
  };
  if (names(a) != names(b)) {
    throw Error("clone/to: the copy of " + (path.empty() ? std::string("the module") : "'" + path + "'") +
                " built by its constructor has the children (" + names(b) + "), the original (" + names(a) +
                "); does options() give the constructor what built the original?");
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    copy_modes_and_extra_state(*a[i].second, *b[i].second, path.empty() ? a[i].first : path + "." + a[i].first);
  }
}

}  // namespace

template <typename T, typename U>
void copy_into_twin(const BasicModule<T>& from, BasicModule<U>& to) {
  copy_modes_and_extra_state(from, to, "");  // first: it names a structure mismatch best
  copy_state(from, to);
}

template void copy_into_twin(const BasicModule<float>&, BasicModule<float>&);
template void copy_into_twin(const BasicModule<float>&, BasicModule<double>&);
template void copy_into_twin(const BasicModule<double>&, BasicModule<float>&);
template void copy_into_twin(const BasicModule<double>&, BasicModule<double>&);

}  // namespace detail

template void copy_state(const BasicModule<float>&, BasicModule<float>&);
template void copy_state(const BasicModule<float>&, BasicModule<double>&);
template void copy_state(const BasicModule<double>&, BasicModule<float>&);
template void copy_state(const BasicModule<double>&, BasicModule<double>&);

}  // namespace nn
