// The default CF model's recurrent loops in C++: the one-object rollout and the encoder's GRU,
// forward and backward through time, on ATen ops (the same kernels as from Python, without the
// interpreter between them). The math is that of cfmodels/fused_rollout.py and
// cfmodels/gru_cell.py, which stay the reference and the fallback; tests/cfmodels/test_native.py
// and test_fused_rollout.py check both against autograd.
//
// Layout: features first. Every activation of a step is (features, N), so that y = W x + b is
// addmm(b, W, x) and each gate (r, z, n) or half (the edge's and the node's share of x) is a block
// of whole rows: every elementwise op runs on contiguous memory (on column slices of (N, 3H) rows
// they ran 2-4x slower). Buffers are (S, features, N); a weight's gradient over all steps is one
// batched matmul, summed.
//
// One difference of float rounding: tanh(a) is computed as 2 sigmoid(2a) - 1 (ATen's CPU tanh
// is about 3x its sigmoid here; the two agree to 2e-7 in float32).
#include <torch/extension.h>

#include <vector>

using at::Tensor;

namespace {

Tensor step(const Tensor& buffer, int64_t t) { return buffer.select(0, t); }

Tensor rows(const Tensor& x, int64_t from, int64_t count) { return x.narrow(0, from, count); }

// relu'(out) * grad into `into` (autograd's own kernel).
void relu_grad(const Tensor& grad, const Tensor& out, Tensor into) {
  at::threshold_backward_out(into, grad, out, 0);
}

// n = tanh(a), in place.
void tanh_by_sigmoid(Tensor a) { a.mul_(2).sigmoid_().mul_(2).sub_(1); }

// Sum over steps of g_t a_t^T: g (S, O, N), a (S, I, N) -> (O, I).
Tensor summed(const Tensor& g, const Tensor& a) { return at::bmm(g, a.transpose(1, 2)).sum(0); }

// Sum over steps and columns: g (S, O, N) -> (O).
Tensor bias_grad(const Tensor& g) { return g.sum({0, 2}); }

// A bias (O) as a full (O, N) matrix, made once per call: addmm copies its `self` into the
// output, and a contiguous copy is several times cheaper than a broadcast one.
Tensor full(const Tensor& bias, int64_t cols) {
  return bias.unsqueeze(1).expand({-1, cols}).contiguous();
}

// A GRU cell over S steps, gate order r, z, n, features first. Each step's gates come from its
// input x (I, N) and state h (H, N): [r, z] = sigmoid(Wih_rz x + Whh_rz h + b_rz) in one
// output, n = tanh(Wih_n x + b_in + r * (Whh_n h + b_hn)). Saved: hs (S + 1, H, N), rz (S, 2H,
// N), ghn (S, H, N: Whh_n h + b_hn), n and hn = h - n (S, H, N).
struct Cell {
  Tensor wih_rz, wih_n, whh_rz, whh_n, b_rz, b_in, b_hn;
  Tensor hs, rz, ghn, n, hn;

  Cell(const Tensor& wih, const Tensor& whh) {
    int64_t h = whh.size(1);
    wih_rz = rows(wih, 0, 2 * h), wih_n = rows(wih, 2 * h, h);
    whh_rz = rows(whh, 0, 2 * h), whh_n = rows(whh, 2 * h, h);
  }

  // Ready to step forward from h0 (H, N) with the biases bih, bhh (3H).
  void start(const Tensor& h0, int64_t steps, const Tensor& bih, const Tensor& bhh) {
    auto o = h0.options();
    int64_t h = h0.size(0), cols = h0.size(1);
    b_rz = full(rows(bih, 0, 2 * h) + rows(bhh, 0, 2 * h), cols);
    b_in = full(rows(bih, 2 * h, h), cols), b_hn = full(rows(bhh, 2 * h, h), cols);
    hs = at::empty({steps + 1, h, cols}, o);
    rz = at::empty({steps, 2 * h, cols}, o);
    ghn = at::empty({steps, h, cols}, o);
    n = at::empty({steps, h, cols}, o);
    hn = at::empty({steps, h, cols}, o);
    step(hs, 0).copy_(h0);
  }

  void save(std::vector<Tensor>& saved) const {
    for (const auto& b : {hs, rz, ghn, n, hn}) saved.push_back(b);
  }

  // Ready to step back, from what `save` appended to `saved` at `first`.
  void restore(const std::vector<Tensor>& saved, size_t first) {
    hs = saved[first], rz = saved[first + 1], ghn = saved[first + 2];
    n = saved[first + 3], hn = saved[first + 4];
  }

  int64_t hidden() const { return n.size(1); }

  // Step t from the input x (I, N): writes h_{t+1}.
  void forward(int64_t t, const Tensor& x) {
    int64_t h = hidden();
    Tensor prev = step(hs, t), rzt = step(rz, t), ghnt = step(ghn, t), nt = step(n, t);
    at::addmm_out(rzt, b_rz, wih_rz, x).addmm_(whh_rz, prev).sigmoid_();
    at::addmm_out(ghnt, b_hn, whh_n, prev);
    at::addmm_out(nt, b_in, wih_n, x).addcmul_(rows(rzt, 0, h), ghnt);
    tanh_by_sigmoid(nt);
    Tensor hnt = step(hn, t), next = step(hs, t + 1);
    at::sub_out(hnt, prev, nt);
    at::addcmul_out(next, nt, rows(rzt, h, h), hnt);
  }

  // grad = dL/dh_{t+1} (H, N) -> dL/dh_t through step t; fills g_gi[t] (3H, N: of the gates'
  // input share Wih x + bih; its r and z rows are also those of Whh h + bhh) and gg_n[t] (H, N:
  // of Whh_n h + b_hn). The input's gradient is Wih^T g_gi[t].
  Tensor backward(int64_t t, const Tensor& grad, const Tensor& g_gi, const Tensor& gg_n) {
    int64_t h = hidden();
    Tensor rzt = step(rz, t), gi = step(g_gi, t);
    Tensor gi_r = rows(gi, 0, h), gi_z = rows(gi, h, h), gi_n = rows(gi, 2 * h, h);
    Tensor gi_rz = rows(gi, 0, 2 * h), ggn = step(gg_n, t);
    Tensor prev = grad * rows(rzt, h, h);
    at::mul_out(gi_z, grad, step(hn, t));
    at::tanh_backward_out(gi_n, grad - prev, step(n, t));
    at::mul_out(gi_r, gi_n, step(ghn, t));
    at::sigmoid_backward_out(gi_rz, gi_rz, rzt);
    at::mul_out(ggn, gi_n, rows(rzt, 0, h));
    prev.addmm_(whh_rz.t(), gi_rz);
    return prev.addmm_(whh_n.t(), ggn);
  }

  // The gradients of Whh (3H, H) and bhh (3H) over every step, after the backward.
  std::vector<Tensor> hidden_grads(const Tensor& g_gi, const Tensor& gg_n) const {
    int64_t h = hidden(), steps = n.size(0);
    Tensor states = hs.narrow(0, 0, steps), g_rz = g_gi.narrow(1, 0, 2 * h);
    return {at::cat({summed(g_rz, states), summed(gg_n, states)}),
            at::cat({bias_grad(g_rz), bias_grad(gg_n)})};
  }
};

}  // namespace

// The rollout forward (cfmodels/fused_rollout.py): x0 (N, D), h0 (N, H), the 15 weights in
// fused_rollout.Weights' order -> [the states x_1..x_S (N, S, D), then the saved buffers].
std::vector<Tensor> rollout_forward(const Tensor& x0, const Tensor& h0,
                                    const std::vector<Tensor>& w, int64_t steps) {
  auto o = x0.options();
  int64_t cols = x0.size(0), dim = x0.size(1), h = h0.size(1);
  Tensor xs = at::empty({steps + 1, dim, cols}, o), xa = at::empty({steps, 2 * h, cols}, o);
  Tensor r0 = at::empty({steps, h, cols}, o), r1 = at::empty_like(r0), msg = at::empty_like(r0);
  Tensor r2 = at::empty_like(r0), dyn = at::empty_like(r0);
  Tensor c = w[1].t().contiguous(), e1b = full(w[3], cols), e2b = full(w[5], cols);
  Tensor n1b = full(w[8], cols), bd = full(w[14], cols);
  step(xs, 0).copy_(x0.t());
  Cell cell(w[9], w[11]);
  cell.start(h0.t(), steps, w[10], w[12]);
  for (int64_t t = 0; t < steps; ++t) {
    Tensor x = step(xs, t), xat = step(xa, t), r0t = step(r0, t), r1t = step(r1, t);
    Tensor mt = step(msg, t), r2t = step(r2, t), dt = step(dyn, t), next = step(xs, t + 1);
    at::addmm_out(xat, c, w[0], x);
    at::clamp_min_out(r0t, rows(xat, 0, h), 0);
    at::addmm_out(r1t, e1b, w[2], r0t).clamp_min_(0);
    at::addmm_out(mt, e2b, w[4], r1t).clamp_min_(0);
    at::addmm_out(r2t, rows(xat, h, h), w[6], mt).clamp_min_(0);
    at::addmm_out(dt, n1b, w[7], r2t).clamp_min_(0);
    cell.forward(t, dt);
    at::addmm_out(next, x, w[13], step(cell.hs, t + 1)).add_(bd);
  }
  // always a copy (never a view of the saved states, whatever N and S)
  std::vector<Tensor> out = {
      xs.narrow(0, 1, steps).permute({2, 0, 1}).clone(at::MemoryFormat::Contiguous)};
  for (const auto& b : {xs, xa, r0, r1, msg, r2, dyn}) out.push_back(b);
  cell.save(out);
  return out;
}

// The rollout backward: the weights, the saved buffers (rollout_forward's list without its
// first entry) and grad (N, S, D) of the states -> the gradients of x0, h0 and of each weight
// (in fused_rollout.Weights' order).
std::vector<Tensor> rollout_backward(const std::vector<Tensor>& w,
                                     const std::vector<Tensor>& saved, const Tensor& grad) {
  const Tensor &xs = saved[0], &xa = saved[1], &r0 = saved[2], &r1 = saved[3];
  const Tensor &msg = saved[4], &r2 = saved[5], &dyn = saved[6];
  int64_t steps = r0.size(0), h = r0.size(1), cols = r0.size(2);
  Cell cell(w[9], w[11]);
  cell.restore(saved, 7);
  auto o = r0.options();
  Tensor g = grad.permute({1, 2, 0}).contiguous();  // (S, D, N)
  Tensor g_xn = at::empty_like(g), g_xa = at::empty_like(xa), g_p1 = at::empty_like(r0);
  Tensor g_p2 = at::empty_like(r0), g_p3 = at::empty_like(r0), gg_n = at::empty_like(r0);
  Tensor g_gi = at::empty({steps, 3 * h, cols}, o);
  Tensor gx = at::zeros({xs.size(1), cols}, o), gh = at::zeros({h, cols}, o);
  Tensor wx_t = w[0].t(), e1_t = w[2].t(), e2_t = w[4].t(), nm_t = w[6].t(), n1_t = w[7].t();
  Tensor wih_t = w[9].t(), wd_t = w[13].t();
  for (int64_t t = steps - 1; t >= 0; --t) {
    Tensor gxn = step(g_xn, t), gxa = step(g_xa, t), gxa_n = rows(gxa, h, h);
    Tensor gp1 = step(g_p1, t), gp2 = step(g_p2, t), gp3 = step(g_p3, t);
    at::add_out(gxn, gx, step(g, t));
    gh = cell.backward(t, gh.addmm_(wd_t, gxn), g_gi, gg_n);  // dL/dh_t
    relu_grad(wih_t.mm(step(g_gi, t)), step(dyn, t), gp3);
    relu_grad(n1_t.mm(gp3), step(r2, t), gxa_n);
    relu_grad(nm_t.mm(gxa_n), step(msg, t), gp2);
    relu_grad(e2_t.mm(gp2), step(r1, t), gp1);
    relu_grad(e1_t.mm(gp1), step(r0, t), rows(gxa, 0, h));
    gx = at::addmm(gxn, wx_t, gxa);  // dL/dx_t
  }
  auto hg = cell.hidden_grads(g_gi, gg_n);
  return {gx.t(), gh.t(),
          summed(g_xa, xs.narrow(0, 0, steps)), g_xa.sum(0).t(),
          summed(g_p1, r0), bias_grad(g_p1),
          summed(g_p2, r1), bias_grad(g_p2),
          summed(g_xa.narrow(1, h, h), msg), summed(g_p3, r2), bias_grad(g_p3),
          summed(g_gi, dyn), bias_grad(g_gi), hg[0], hg[1],
          summed(g_xn, cell.hs.narrow(0, 1, steps)), bias_grad(g_xn)};
}

// The encoder's GRU forward (cfmodels/fused_gru.py) from h = 0: e (N, T, H_in), Wih (3H, H_in),
// bih, Whh (3H, H), bhh -> [the last state (N, H), then the saved buffers].
std::vector<Tensor> gru_forward(const Tensor& e, const Tensor& wih, const Tensor& bih,
                                const Tensor& whh, const Tensor& bhh) {
  int64_t cols = e.size(0), steps = e.size(1);
  Tensor et = e.permute({1, 2, 0}).contiguous();  // (T, H_in, N)
  Cell cell(wih, whh);
  cell.start(at::zeros({whh.size(1), cols}, e.options()), steps, bih, bhh);
  for (int64_t t = 0; t < steps; ++t) cell.forward(t, step(et, t));
  std::vector<Tensor> out = {step(cell.hs, steps).t().clone(at::MemoryFormat::Contiguous), et};
  cell.save(out);
  return out;
}

// The encoder's GRU backward: the saved buffers (gru_forward's list without its first entry),
// the gradient of the last state (N, H), Wih and Whh -> the gradients of e, Wih, bih, Whh, bhh.
std::vector<Tensor> gru_backward(const std::vector<Tensor>& saved, const Tensor& grad,
                                 const Tensor& wih, const Tensor& whh) {
  const Tensor& et = saved[0];
  int64_t steps = et.size(0), cols = et.size(2), h = whh.size(1);
  Cell cell(wih, whh);
  cell.restore(saved, 1);
  Tensor g_gi = at::empty({steps, 3 * h, cols}, grad.options()), g_et = at::empty_like(et);
  Tensor gg_n = at::empty_like(cell.n), gh = grad.t().contiguous(), wih_t = wih.t();
  for (int64_t t = steps - 1; t >= 0; --t) {
    gh = cell.backward(t, gh, g_gi, gg_n);
    Tensor g_e = step(g_et, t);
    at::mm_out(g_e, wih_t, step(g_gi, t));
  }
  auto hg = cell.hidden_grads(g_gi, gg_n);
  return {g_et.permute({2, 0, 1}), summed(g_gi, et), bias_grad(g_gi), hg[0], hg[1]};
}

PYBIND11_MODULE(TORCH_EXTENSION_NAME, m) {
  m.def("rollout_forward", &rollout_forward);
  m.def("rollout_backward", &rollout_backward);
  m.def("gru_forward", &gru_forward);
  m.def("gru_backward", &gru_backward);
}
