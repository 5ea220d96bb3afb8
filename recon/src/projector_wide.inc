// The vector type the projection kernels (projector_kernels.inc) are written against: kLanes
// float lanes as kRegisters native registers, each operation applied register by register.
// Independent registers let the CPU overlap their dependency chains (the kernels are long chains
// of divisions, square roots and table lookups). V is a number type of core's optics templates
// (core/number.h): it has their arithmetic, Sqrt, Div, Min, the comparisons (giving lane masks,
// also of type V), And, Or, Not and Select, found by argument-dependent lookup, and T(c)
// broadcasts a constant. Included by projectors.cpp inside each ISA's namespace, after that
// namespace has defined its native register types R (float) and RI (int32), kRegisters, and the
// native operations N*: NLoad, NStore, NSet, NAdd, NSub, NMul, NDiv, NSqrt, NMin, NAnd, NOr, NNot,
// NGt, NGe, NLt, NLe (all-ones / all-zeros lanes), NSelect, NTruncate, NToFloat and NGather.

static_assert(kLanes % kRegisters == 0);
constexpr int kRegisterLanes = kLanes / kRegisters;

// Table indices (int32 lanes).
struct I {
  RI r[kRegisters];
};
struct V {
  R r[kRegisters];
  V() = default;
  // Every lane c, rounded to float (the templates' constants: exact, or as float(c) rounds).
  template <typename S>
  requires std::is_arithmetic_v<S>
  explicit V(S c) {
    const R x = NSet(static_cast<float>(c));
    for (int k = 0; k < kRegisters; ++k) r[k] = x;
  }
  // Each lane's index as a number (as T(i) converts an int index for plain numbers).
  explicit V(I i) {
    for (int k = 0; k < kRegisters; ++k) r[k] = NToFloat(i.r[k]);
  }
};

template <typename Out, typename F>
inline Out EachRegister(F&& f) {
  Out out;
  for (int k = 0; k < kRegisters; ++k) out.r[k] = f(k);
  return out;
}

inline V Load(const float* p) {
  return EachRegister<V>([&](int k) { return NLoad(p + k * kRegisterLanes); });
}
inline void Store(float* p, V x) {
  for (int k = 0; k < kRegisters; ++k) NStore(p + k * kRegisterLanes, x.r[k]);
}
inline V Set(float s) {
  const R x = NSet(s);
  return EachRegister<V>([&](int) { return x; });
}
inline V operator+(V a, V b) {
  return EachRegister<V>([&](int k) { return NAdd(a.r[k], b.r[k]); });
}
inline V operator-(V a, V b) {
  return EachRegister<V>([&](int k) { return NSub(a.r[k], b.r[k]); });
}
inline V operator*(V a, V b) {
  return EachRegister<V>([&](int k) { return NMul(a.r[k], b.r[k]); });
}
inline V operator/(V a, V b) {
  return EachRegister<V>([&](int k) { return NDiv(a.r[k], b.r[k]); });
}
inline V Div(V a, V b) {
  return a / b;
}
inline V Sqrt(V a) {
  return EachRegister<V>([&](int k) { return NSqrt(a.r[k]); });
}
inline V Min(V a, V b) {
  return EachRegister<V>([&](int k) { return NMin(a.r[k], b.r[k]); });
}
// Comparisons give masks: lanes of all ones (true) or all zeros (false; also for NaN).
inline V Gt(V a, V b) {
  return EachRegister<V>([&](int k) { return NGt(a.r[k], b.r[k]); });
}
inline V Ge(V a, V b) {
  return EachRegister<V>([&](int k) { return NGe(a.r[k], b.r[k]); });
}
inline V Lt(V a, V b) {
  return EachRegister<V>([&](int k) { return NLt(a.r[k], b.r[k]); });
}
inline V Le(V a, V b) {
  return EachRegister<V>([&](int k) { return NLe(a.r[k], b.r[k]); });
}
inline V And(V a, V b) {
  return EachRegister<V>([&](int k) { return NAnd(a.r[k], b.r[k]); });
}
inline V Or(V a, V b) {
  return EachRegister<V>([&](int k) { return NOr(a.r[k], b.r[k]); });
}
inline V Not(V a) {
  return EachRegister<V>([&](int k) { return NNot(a.r[k]); });
}
// mask ? a : b.
inline V Select(V mask, V a, V b) {
  return EachRegister<V>([&](int k) { return NSelect(mask.r[k], a.r[k], b.r[k]); });
}
// Table indices.
inline I Truncate(V a) {
  return EachRegister<I>([&](int k) { return NTruncate(a.r[k]); });
}
inline V Gather(const float* table, I index) {
  return EachRegister<V>([&](int k) { return NGather(table, index.r[k]); });
}
