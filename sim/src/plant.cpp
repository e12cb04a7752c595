// The simulated plants. Each one is a models:: equation set run through
// ModelPlant: f(x) is the model at u = 0, and g, df/dx, dg/dx come from
// running the same templated equations on dual numbers, so they are exact
// derivatives of what step() computes and the equations exist only once.
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "adp/sim/dual.hpp"
#include "adp/sim/plant.hpp"

namespace adp::sim {

Mat Plant::jacobian_x(const Vec& x, const Vec& u) const {
  Mat J = df_dx(x);
  const std::vector<Mat> dg = dg_dx(x);
  for (int j = 0; j < m(); ++j) J += dg[static_cast<std::size_t>(j)] * u(j);
  return J;
}

namespace {

template <class Model>
class ModelPlant final : public Plant {
  static constexpr int N = Model::n, M = Model::m;
  using D1 = ad::Dual<double>;
  using D2 = ad::Dual<D1>;

 public:
  ModelPlant(std::string name, std::vector<double> theta) : name_(std::move(name)), theta_(std::move(theta)) {}

  int n() const override { return N; }
  int m() const override { return M; }
  std::string name() const override { return name_; }
  std::vector<double> parameters() const override { return theta_; }

  Vec f(const Vec& x) const override {
    check(x);
    double xs[N], us[M] = {}, y[N];
    for (int i = 0; i < N; ++i) xs[i] = x(i);
    Model::step(xs, us, y, theta_.data());
    Vec out(N);
    for (int i = 0; i < N; ++i) out(i) = y[i];
    return out;
  }

  // Column j is d x_next / d u_j (exact: the model is affine in u).
  Mat g(const Vec& x) const override {
    check(x);
    Mat out(N, M);
    D1 xs[N], us[M], y[N];
    for (int j = 0; j < M; ++j) {
      for (int i = 0; i < N; ++i) xs[i] = D1(x(i), 0.0);
      for (int l = 0; l < M; ++l) us[l] = D1(0.0, l == j ? 1.0 : 0.0);
      Model::step(xs, us, y, theta_.data());
      for (int i = 0; i < N; ++i) out(i, j) = y[i].b;
    }
    return out;
  }

  Mat df_dx(const Vec& x) const override {
    check(x);
    Mat out(N, N);
    D1 xs[N], us[M], y[N];
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < N; ++i) xs[i] = D1(x(i), i == k ? 1.0 : 0.0);
      for (int l = 0; l < M; ++l) us[l] = D1(0.0, 0.0);
      Model::step(xs, us, y, theta_.data());
      for (int i = 0; i < N; ++i) out(i, k) = y[i].b;
    }
    return out;
  }

  // dg[j](r, k) = d^2 x_next_r / (d x_k d u_j): the inner dual direction is
  // x_k, the outer one u_j.
  std::vector<Mat> dg_dx(const Vec& x) const override {
    check(x);
    std::vector<Mat> out(static_cast<std::size_t>(M), Mat(N, N));
    D2 xs[N], us[M], y[N];
    for (int j = 0; j < M; ++j) {
      for (int k = 0; k < N; ++k) {
        for (int i = 0; i < N; ++i) xs[i] = D2(D1(x(i), i == k ? 1.0 : 0.0), D1(0.0, 0.0));
        for (int l = 0; l < M; ++l) us[l] = D2(D1(0.0, 0.0), D1(l == j ? 1.0 : 0.0, 0.0));
        Model::step(xs, us, y, theta_.data());
        for (int i = 0; i < N; ++i) out[static_cast<std::size_t>(j)](i, k) = y[i].b.b;
      }
    }
    return out;
  }

 private:
  void check(const Vec& x) const {
    if (x.size() != N)
      throw std::invalid_argument("plant '" + name_ + "': state has " + std::to_string(x.size()) +
                                  " entries, expected " + std::to_string(N));
  }

  std::string name_;
  std::vector<double> theta_;
};

struct Entry {
  const char* name;
  std::vector<double> nominal;
  std::unique_ptr<Plant> (*make)(std::string, std::vector<double>);
};

template <class Model>
Entry entry(const char* name) {
  return Entry{name, std::vector<double>(Model::nominal, Model::nominal + Model::p),
               [](std::string nm, std::vector<double> theta) -> std::unique_ptr<Plant> {
                 return std::make_unique<ModelPlant<Model>>(std::move(nm), std::move(theta));
               }};
}

const std::vector<Entry>& registry() {
  static const std::vector<Entry> plants = {
      entry<models::Example1>("example1"),
      entry<models::Pendulum>("pendulum"),
      entry<models::Cubic3>("cubic3"),
      entry<models::TwoInput>("twoinput"),
  };
  return plants;
}

const Entry& find(const std::string& name) {
  for (const Entry& e : registry())
    if (name == e.name) return e;
  std::string known;
  for (const Entry& e : registry()) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw std::invalid_argument("unknown plant '" + name + "' (known: " + known + ")");
}

}  // namespace

std::unique_ptr<Plant> make_plant(const std::string& name) {
  const Entry& e = find(name);
  return e.make(e.name, e.nominal);
}

std::unique_ptr<Plant> make_plant(const std::string& name, double drift) {
  if (!std::isfinite(drift)) throw std::invalid_argument("plant drift must be finite");
  const Entry& e = find(name);
  std::vector<double> theta = e.nominal;
  for (double& t : theta) t *= 1.0 + drift;
  return e.make(e.name, std::move(theta));
}

std::unique_ptr<Plant> make_plant_with_parameters(const std::string& name, const std::vector<double>& theta) {
  const Entry& e = find(name);
  if (theta.size() != e.nominal.size())
    throw std::invalid_argument("plant '" + name + "' takes " + std::to_string(e.nominal.size()) +
                                " coefficients, got " + std::to_string(theta.size()));
  for (double t : theta)
    if (!std::isfinite(t)) throw std::invalid_argument("plant '" + name + "': non-finite coefficient");
  return e.make(e.name, theta);
}

std::vector<double> nominal_parameters(const std::string& name) { return find(name).nominal; }

std::vector<std::string> plant_names() {
  std::vector<std::string> out;
  for (const Entry& e : registry()) out.emplace_back(e.name);
  return out;
}

}  // namespace adp::sim
