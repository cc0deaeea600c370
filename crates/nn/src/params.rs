//! The flat parameter layout: one contiguous buffer, a table of named tensors into it.

use serde::{Deserialize, Serialize};

/// The parameters as an inference step reads them ([`crate::ActorCritic::step`]): the
/// flat buffer, and the same buffer with every matrix transposed in place, so that a
/// product of a few rows (one row per environment) reads contiguous rows of `W^T`
/// instead of packing `W` on every call ([`crate::Linear::forward_step`]; the same bits).
#[derive(Clone, Copy, Debug)]
pub struct StepParams<'a, T> {
    /// The flat buffer.
    pub params: &'a [T],
    /// The same buffer with every two-dimensional tensor `W` (`[out, in]`) replaced by
    /// `W^T` (`[in, out]`, row-major) at the same offset, the rest as stored
    /// ([`transpose_matrices`]).
    pub transposed: &'a [T],
}

/// [`StepParams::transposed`] of `params`, whose tensors `tensors` lists.
pub fn transpose_matrices<T: Copy>(params: &[T], tensors: &[TensorInfo]) -> Vec<T> {
    let mut out = params.to_vec();
    for t in tensors {
        if let [o, i] = t.shape[..] {
            crate::linear::transpose(&params[t.range()], o, i, &mut out[t.range()]);
        }
    }
    out
}

/// One named tensor inside a flat parameter buffer.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TensorInfo {
    /// PyTorch `state_dict` key, e.g. `gru.weight_ih_l0`.
    pub name: String,
    /// Shape in PyTorch order (a Linear weight is `[out, in]`).
    pub shape: Vec<usize>,
    /// Offset of the first element in the flat buffer.
    pub offset: usize,
}

impl TensorInfo {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }
    /// True for a tensor with no elements.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The element range of this tensor in the flat buffer.
    pub fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.len()
    }
}

/// Builds a [`TensorInfo`] table by appending tensors one after another.
#[derive(Clone, Debug, Default)]
pub struct LayoutBuilder {
    tensors: Vec<TensorInfo>,
    len: usize,
    prefix: String,
}

impl LayoutBuilder {
    /// Appends a tensor (named with the current prefix, see
    /// [`LayoutBuilder::set_prefix`]) and returns its offset.
    pub fn push(&mut self, name: impl Into<String>, shape: &[usize]) -> usize {
        let offset = self.len;
        let name = name.into();
        let info = TensorInfo {
            name: if self.prefix.is_empty() {
                name
            } else {
                format!("{}{name}", self.prefix)
            },
            shape: shape.to_vec(),
            offset,
        };
        self.len += info.len();
        self.tensors.push(info);
        offset
    }
    /// Puts `prefix` before the name of every tensor pushed from now on (`""` for none):
    /// how a second copy of a body (the critic's own) gets names of its own without the
    /// body knowing.
    pub fn set_prefix(&mut self, prefix: &str) {
        self.prefix = prefix.to_string();
    }
    /// Total number of scalars so far.
    pub fn len(&self) -> usize {
        self.len
    }
    /// True when nothing has been pushed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The finished table.
    pub fn finish(self) -> Vec<TensorInfo> {
        self.tensors
    }
}
