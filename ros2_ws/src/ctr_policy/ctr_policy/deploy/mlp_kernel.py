"""A compiled one-sample kernel for :meth:`ctr_policy.deploy.numpy_policy.NumpyPolicy.act_one` (numba).

The same computation as NumpyPolicy's NumPy one-sample path: the affine input features
``F @ [obs, goal, 1]`` with their clip and tanh, then ``relu(W x + b)`` per hidden layer and
``tanh(W x + b)`` at the output (the actor mu(s | theta_mu) of the paper's "Policy learning"), in one
compiled call instead of about fourteen NumPy calls. Two things make it cheaper than BLAS here,
not only the saved call overhead:

* the weights are kept in float32, as the torch actor holds them, so a 3 x 256 network's weights
  are half the bytes (about 0.5 MB, against a 512 kB L2 cache per core here); each product
  is still formed and summed in float64, so the result is the float64 computation of the torch
  weights, the reference NumpyPolicy matches (``test_numpy_policy.py``);
* each layer is written as a sum of weight rows scaled by its inputs (the weights stored
  transposed, one contiguous row per input unit), which vectorises over the output units
  without reordering any sum, and skips the rows of inputs that the previous ReLU set to zero;
  four rows are added per pass over the outputs (in input order, so the same roundings), which
  cuts the loads and stores of the outputs fourfold (actions bit for bit those of one row per
  pass; timing in ``docs/benchmarks.md``);
* all layers' weights, biases and outputs sit in three flat buffers, so a call passes ten plain
  arguments (numba's dispatch of a tuple of arrays per layer cost about twice as much).

numba is optional: :data:`AVAILABLE` is False where it does not import, and NumpyPolicy then
uses its NumPy path. Compiled code is cached beside this file (``cache=True``), so only the first
process on a machine pays the compilation (about a second or two here).
"""

from __future__ import annotations

import numpy as np

try:  # numba is a pinned dependency (requirements/python.txt); without it the NumPy path is used
    import numba
except ImportError:  # pragma: no cover - exercised only where numba is missing
    numba = None

__all__ = ["AVAILABLE", "MlpKernel"]

AVAILABLE = numba is not None

if AVAILABLE:

    @numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")
    def _affine(x_in, weight_t, bias, y, relu):
        """``y = W x + b`` with ``weight_t = W.T`` and ``x, b, y`` float64; ReLU when ``relu``.

        The rows of the nonzero inputs are added four at a time, in input order, so each output is
        the same sequence of float64 roundings as one row at a time (bit for bit), with a quarter of
        the loads and stores of ``y``.
        """
        n_out = y.shape[0]
        for k in range(n_out):
            y[k] = bias[k]
        nonzero = np.empty(x_in.shape[0], np.int64)
        m = 0
        for j in range(x_in.shape[0]):
            if x_in[j] != 0.0:
                nonzero[m] = j
                m += 1
        i = 0
        while i + 4 <= m:
            ja, jb, jc, jd = nonzero[i], nonzero[i + 1], nonzero[i + 2], nonzero[i + 3]
            xa, xb, xc, xd = x_in[ja], x_in[jb], x_in[jc], x_in[jd]
            ra, rb, rc, rd = weight_t[ja], weight_t[jb], weight_t[jc], weight_t[jd]
            for k in range(n_out):
                y[k] = (((y[k] + xa * ra[k]) + xb * rb[k]) + xc * rc[k]) + xd * rd[k]
            i += 4
        while i < m:
            xa, ra = x_in[nonzero[i]], weight_t[nonzero[i]]
            for k in range(n_out):
                y[k] += xa * ra[k]
            i += 1
        if relu:
            for k in range(n_out):
                if y[k] < 0.0:
                    y[k] = 0.0

    @numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")
    def _act(inputs32, features, clip_lo, clip_hi, n_clipped, x0, weights, biases, outputs, shapes):
        """The action for float32 inputs ``[obs, goal]``: features then the MLP (see the module docstring).

        Layer i is ``weights[w:w + n_in * n_out]`` (W.T, row-major), ``biases[o:o + n_out]`` and its
        output ``outputs[o:o + n_out]``, with ``(n_in, n_out, w, o) = shapes[i]``: flat buffers, so that
        a call passes ten plain arguments (numba's dispatch of a tuple of arrays per layer cost more).
        """
        n_in = inputs32.shape[0]
        for i in range(features.shape[0]):
            s = features[i, n_in]  # the constant column (the trailing 1 of [obs, goal, 1])
            for j in range(n_in):
                s += features[i, j] * np.float64(inputs32[j])
            x0[i] = s
        for i in range(n_clipped):
            if x0[i] > clip_hi[i]:
                x0[i] = clip_hi[i]
            elif x0[i] < clip_lo[i]:
                x0[i] = clip_lo[i]
        for i in range(n_clipped, features.shape[0]):
            x0[i] = np.tanh(x0[i])
        x = x0
        last = shapes.shape[0] - 1
        for i in range(last + 1):
            rows, cols, w, o = shapes[i, 0], shapes[i, 1], shapes[i, 2], shapes[i, 3]
            y = outputs[o:o + cols]
            _affine(x, weights[w:w + rows * cols].reshape((rows, cols)), biases[o:o + cols], y, i < last)
            x = y
        action = np.empty(x.shape[0])
        for k in range(x.shape[0]):
            action[k] = np.tanh(x[k])
        return action


def non_float32_weights(linears) -> list[int]:
    """Indices of the ``(weight, bias)`` pairs whose weights hold values that are not float32 (empty: all are)."""
    return [i for i, (weight, _) in enumerate(linears) if not np.array_equal(np.asarray(weight).astype(np.float32), weight)]


class MlpKernel:
    """The compiled one-sample path of a plain MLP actor (Linear and ReLU layers, tanh output).

    ``features`` is NumpyPolicy's affine feature matrix (features x (obs + goal + 1)); the first
    ``n_clipped`` features are clipped to ``[clip_lo, clip_hi]``, the rest go through tanh.
    ``linears`` are the actor's ``(weight, bias)`` pairs in order, as float32 or float64 arrays
    holding float32 values. :meth:`act` takes the float32 ``[obs, goal]`` vector.
    """

    def __init__(self, features: np.ndarray, n_clipped: int, clip_lo: np.ndarray, clip_hi: np.ndarray,
                 linears: list[tuple[np.ndarray, np.ndarray]]):
        if not AVAILABLE:
            raise RuntimeError("MlpKernel: numba is not installed (pip install -r requirements/python.txt)")
        bad = non_float32_weights(linears)
        if bad:
            raise ValueError(f"linears[{bad[0]}]: weights must be float32 values (the torch actor's)")
        self._features = np.ascontiguousarray(features, dtype=np.float64)
        self._n_clipped = int(n_clipped)
        self._clip_lo = np.ascontiguousarray(clip_lo, dtype=np.float64)
        self._clip_hi = np.ascontiguousarray(clip_hi, dtype=np.float64)
        self._x0 = np.zeros(self._features.shape[0])
        shapes = [np.asarray(weight).shape[::-1] for weight, _ in linears]  # (n_in, n_out) per layer
        w_offsets = np.cumsum([0] + [rows * cols for rows, cols in shapes])
        o_offsets = np.cumsum([0] + [cols for _, cols in shapes])
        self._weights = np.empty(int(w_offsets[-1]), dtype=np.float32)
        self._biases = np.empty(int(o_offsets[-1]))
        self._outputs = np.zeros(int(o_offsets[-1]))
        self._shapes = np.array([(rows, cols, w_offsets[i], o_offsets[i]) for i, (rows, cols) in enumerate(shapes)], dtype=np.int64)
        # Per layer (W.T, b, output): views into the flat buffers the kernel reads.
        self._layers = tuple(
            (self._weights[w_offsets[i]:w_offsets[i + 1]].reshape(rows, cols), self._biases[o_offsets[i]:o_offsets[i + 1]],
             self._outputs[o_offsets[i]:o_offsets[i + 1]])
            for i, (rows, cols) in enumerate(shapes))
        for (weight, bias), (weight_t, bias_view, _) in zip(linears, self._layers):
            weight_t[...] = np.asarray(weight).T
            bias_view[...] = bias
        self.act(np.zeros(self._features.shape[1] - 1, dtype=np.float32))  # compile (or load the cache) now

    def act(self, inputs32: np.ndarray) -> np.ndarray:
        """The action (a new float64 array) for the float32 vector ``[obs, goal]``."""
        return _act(inputs32, self._features, self._clip_lo, self._clip_hi, self._n_clipped, self._x0,
                    self._weights, self._biases, self._outputs, self._shapes)
