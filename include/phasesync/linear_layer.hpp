// The product y = W x + b of one Linear (or GRU gate) layer, for one input column or a batch, the
// arithmetic behind every actor step (Section VI-E): 0.55 M multiply-adds per step for the paper's
// actor, against a few thousand flops for everything else in the control step.
//
// One rounding rule for every shape: each output y[i] is accumulated alone, acc = 0, then
// acc += W[i][k] * x[k] for k = 0, 1, ..., cols - 1 in that order, and y[i] = acc + b[i]. The
// tiling below (rows in registers, batch columns side by side) never splits or reorders a sum, so
// a column of a batch is bit-identical to the same column alone, whatever the batch size, and the
// one-column kernel is the batch kernel with one column. That holds without fused multiply-adds.
// A compiler that contracts a * b + c into one (GCC by default, -ffp-contract=fast, for a core
// with FMA: -march=native on x86, arm-none-eabi-g++ for the Cortex-M7) decides per loop, so the
// one-column kernel, the tiles and packed weights may then round differently: the same sums in
// the same order, within a rounding per term (tests/test_linear_layer.cpp, kMayContract).
//
// Why not Eigen's general matrix-vector product: its column blocking depends on the shapes and its
// scalar fallback on a core without SIMD spends about three instructions per multiply-add (the
// paper-size actor took 3.3x its multiply-add count on a Cortex-M7; bench/README.md). Here a tile
// of kRowTile rows keeps its accumulators in registers and reads each weight once: one load and one
// multiply-add per weight, plus one load of x[k] per tile column (docs/decisions.md).
//
// Layout: W column-major [rows x cols] with leading dimension `rows` (Eigen's default, the layout
// RecurrentActorView documents), x column-major [cols x batch] with leading dimension ldx, y
// [rows x batch] with leading dimension ldy. Real-time: noexcept, no heap, no I/O; float and
// double.
#pragma once

#include <Eigen/Core>

namespace phasesync {
namespace detail {

// One tile: rows [row, row + R) of W times columns [0, C) of x.
template <typename S, int R, int C>
void linear_tile(const S* w, Eigen::Index rows, Eigen::Index cols, const S* x, Eigen::Index ldx,
                 const S* b, S* y, Eigen::Index ldy) noexcept {
  using Col = Eigen::Matrix<S, R, 1>;
  Eigen::Matrix<S, R, C> acc = Eigen::Matrix<S, R, C>::Zero();
  for (Eigen::Index k = 0; k < cols; ++k) {
    const Eigen::Map<const Col> wk(w + k * rows);
    for (int c = 0; c < C; ++c) acc.col(c) += wk * x[c * ldx + k];
  }
  const Eigen::Map<const Col> bias(b);
  for (int c = 0; c < C; ++c) Eigen::Map<Col>(y + c * ldy) = acc.col(c) + bias;
}

// Rows in tiles of R, then of R / 2, ... down to single rows: the same sums in every case.
template <typename S, int R, int C>
void linear_rows(const S* w, Eigen::Index rows, Eigen::Index cols, Eigen::Index row, const S* x,
                 Eigen::Index ldx, const S* b, S* y, Eigen::Index ldy) noexcept {
  for (; row + R <= rows; row += R) {
    linear_tile<S, R, C>(w + row, rows, cols, x, ldx, b + row, y + row, ldy);
  }
  if constexpr (R > 1) linear_rows<S, R / 2, C>(w, rows, cols, row, x, ldx, b, y, ldy);
}

// Columns [0, batch) of one row tile: blocks of C columns, the rest in blocks of C / 2, ... 1.
template <typename S, int R, int C>
void linear_tile_columns(const S* w, Eigen::Index rows, Eigen::Index cols, const S* x,
                         Eigen::Index ldx, Eigen::Index batch, const S* b, S* y,
                         Eigen::Index ldy) noexcept {
  Eigen::Index j = 0;
  for (; j + C <= batch; j += C) {
    linear_tile<S, R, C>(w, rows, cols, x + j * ldx, ldx, b, y + j * ldy, ldy);
  }
  if constexpr (C > 1) {
    linear_tile_columns<S, R, C / 2>(w, rows, cols, x + j * ldx, ldx, batch - j, b, y + j * ldy,
                                     ldy);
  }
}

// The batch: each row tile stays in cache while it meets every column block of the batch. With
// Packed, w is pack_linear_weights' layout: the tile at `row` starts at row * cols and holds its
// R rows side by side for each k (column stride R instead of rows).
template <typename S, int R, int C, bool Packed>
void linear_rows_batch(const S* w, Eigen::Index rows, Eigen::Index cols, Eigen::Index row,
                       const S* x, Eigen::Index ldx, Eigen::Index batch, const S* b, S* y,
                       Eigen::Index ldy) noexcept {
  for (; row + R <= rows; row += R) {
    const S* tile = Packed ? w + row * cols : w + row;
    linear_tile_columns<S, R, C>(tile, Packed ? R : rows, cols, x, ldx, batch, b + row, y + row,
                                 ldy);
  }
  if constexpr (R > 1) {
    linear_rows_batch<S, R / 2, C, Packed>(w, rows, cols, row, x, ldx, batch, b, y, ldy);
  }
}

template <typename S, int R>
void pack_rows(const S* w, Eigen::Index rows, Eigen::Index cols, Eigen::Index row,
               S* packed) noexcept {
  for (; row + R <= rows; row += R) {
    S* tile = packed + row * cols;
    for (Eigen::Index k = 0; k < cols; ++k) {
      for (int i = 0; i < R; ++i) tile[k * R + i] = w[k * rows + row + i];
    }
  }
  if constexpr (R > 1) pack_rows<S, R / 2>(w, rows, cols, row, packed);
}

// One column with SIMD: y += W[:, k] x[k] for four columns k at a time, written so that each
// y[i] still takes the four terms one after another, in order (the same sums as a row tile). The
// weights stream through memory in storage order, which matters more than registers on a core
// whose 2 MB of weights come from cache: a row tile walks them with a stride of `rows`.
template <typename S>
void linear_column_stream(const S* w, Eigen::Index rows, Eigen::Index cols, const S* x, const S* b,
                          S* y) noexcept {
  using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;
  Eigen::Map<Vec> yv(y, rows);
  auto col = [&](Eigen::Index k) { return Eigen::Map<const Vec>(w + k * rows, rows); };
  yv.setZero();
  Eigen::Index k = 0;
  for (; k + 4 <= cols; k += 4) {
    yv = (((yv + col(k) * x[k]) + col(k + 1) * x[k + 1]) + col(k + 2) * x[k + 2]) +
         col(k + 3) * x[k + 3];
  }
  for (; k < cols; ++k) yv = yv + col(k) * x[k];
  yv = yv + Eigen::Map<const Vec>(b, rows);
}

// Register budgets, from the SIMD width P (scalars per Eigen packet) of the build:
//   one column: 24 rows on a core without SIMD (a Cortex-M7 has 32 single-precision registers:
//     24 accumulators, x[k] and a weight); with SIMD, linear_column_stream instead;
//   a batch: 2 packets of rows times 4 columns (8 of 16 vector registers), 8 columns where there
//     are 32 (AVX-512), so that each weight loaded serves four or eight batch columns.
template <typename S>
inline constexpr int kPacket = Eigen::internal::packet_traits<S>::size;
inline constexpr int kSingleRowTile = 24;  // used without SIMD only
template <typename S>
inline constexpr int kBatchRowTile = kPacket<S> == 1 ? 4 : 2 * kPacket<S>;
inline constexpr int kBatchColumnTile = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS >= 32 ? 8 : 4;

}  // namespace detail

// y = W x + b for one column: W [rows x cols], x [cols], b and y [rows]. y must not alias x.
template <typename S>
void linear_layer(const S* w, Eigen::Index rows, Eigen::Index cols, const S* x, const S* b,
                  S* y) noexcept {
  if constexpr (detail::kPacket<S> == 1) {
    detail::linear_rows<S, detail::kSingleRowTile, 1>(w, rows, cols, 0, x, cols, b, y, rows);
  } else {
    detail::linear_column_stream(w, rows, cols, x, b, y);
  }
}

// Y = W X + b for `batch` columns: X [cols x batch] (leading dimension ldx), Y [rows x batch]
// (leading dimension ldy). Column j of Y is bit-identical to linear_layer on column j of X.
template <typename S>
void linear_layer_batch(const S* w, Eigen::Index rows, Eigen::Index cols, const S* x,
                        Eigen::Index ldx, Eigen::Index batch, const S* b, S* y,
                        Eigen::Index ldy) noexcept {
  detail::linear_rows_batch<S, detail::kBatchRowTile<S>, detail::kBatchColumnTile, false>(
      w, rows, cols, 0, x, ldx, batch, b, y, ldy);
}

// The weights W [rows x cols] (column-major) re-laid out for linear_layer_batch_packed: the row
// tiles of the batch kernel one after another, each with its rows side by side for every column
// k, so that a tile's weights stream through memory in the order the kernel reads them (with the
// column-major layout each k of a tile is a separate cache line `rows` scalars away, and the
// paper-size actor's 2.2 MB of float weights come from L3 at every batched step). packed holds
// rows * cols scalars. Not real-time only in that it runs once, when the weights are loaded.
template <typename S>
void pack_linear_weights(const S* w, Eigen::Index rows, Eigen::Index cols, S* packed) noexcept {
  detail::pack_rows<S, detail::kBatchRowTile<S>>(w, rows, cols, 0, packed);
}

// linear_layer_batch over packed weights: the same sums in the same order, so the same bits.
template <typename S>
void linear_layer_batch_packed(const S* packed, Eigen::Index rows, Eigen::Index cols, const S* x,
                               Eigen::Index ldx, Eigen::Index batch, const S* b, S* y,
                               Eigen::Index ldy) noexcept {
  detail::linear_rows_batch<S, detail::kBatchRowTile<S>, detail::kBatchColumnTile, true>(
      packed, rows, cols, 0, x, ldx, batch, b, y, ldy);
}

}  // namespace phasesync
