//! The model's weights as plain vectors, and the per-row forward pass in plain Rust.
//!
//! The same struct seeds a fresh burn network (the initial weights are drawn here, see
//! [`init`](crate::init)) and feeds the [`CompiledModel`](crate::CompiledModel), which never
//! touches burn.

use mead_abstraction::Identity;
use mead_abstraction::rng::component_rng;

use crate::AttentionConfig;
use crate::init::{kaiming_uniform, random_identity_vector};

/// One affine layer y = x·W + b, W stored row-major as `[d_in][d_out]` (burn's layout).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Dense {
    pub d_in: usize,
    pub d_out: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

impl Dense {
    /// burn's default initialisation, drawn from `rng`.
    pub(crate) fn init(
        rng: &mut mead_abstraction::rng::ComponentRng,
        d_in: usize,
        d_out: usize,
    ) -> Self {
        let weight = kaiming_uniform(rng, d_in, d_in * d_out);
        let bias = kaiming_uniform(rng, d_in, d_out);
        Self {
            d_in,
            d_out,
            weight,
            bias,
        }
    }

    /// A layer of the same sizes with no values (the base of a same-shaped layer).
    pub fn shape(&self) -> Self {
        Self {
            d_in: self.d_in,
            d_out: self.d_out,
            weight: Vec::new(),
            bias: Vec::new(),
        }
    }

    /// y = x·W + b (optionally ReLU'd) for one input row, accumulated in f64. Zero inputs are
    /// skipped, which makes the one-hot half of an item vector nearly free.
    pub fn forward(&self, x: &[f32], relu: bool) -> Vec<f32> {
        debug_assert_eq!(x.len(), self.d_in);
        let mut y: Vec<f64> = self.bias.iter().map(|&b| f64::from(b)).collect();
        for (k, &a) in x.iter().enumerate() {
            if a != 0.0 {
                let a = f64::from(a);
                let w = &self.weight[k * self.d_out..(k + 1) * self.d_out];
                for (yj, &wj) in y.iter_mut().zip(w) {
                    *yj += a * f64::from(wj);
                }
            }
        }
        y.into_iter()
            .map(|yj| if relu { yj.max(0.0) } else { yj } as f32)
            .collect()
    }
}

/// What one vocabulary row contributes to the attention as key and as query (the query
/// scaled by 1/√d_k).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RowTables {
    pub key: Vec<f32>,
    pub query: Vec<f32>,
}

/// Every weight of the attention model.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Weights {
    pub enc1: Dense,
    pub enc2: Dense,
    pub key: Dense,
    pub query: Dense,
    pub value: Dense,
    /// The logit layer d_k → 1.
    pub out: Dense,
    /// The trainable identity embeddings (`identities × identity_dim`), random kind only.
    pub identity_table: Option<Vec<f32>>,
}

impl Weights {
    /// Fresh weights for weight-init seed `seed`; `table_identities` are the identities of the
    /// trainable embedding table (`None` for frozen text embeddings).
    pub fn init(
        config: &AttentionConfig,
        seed: u64,
        table_identities: Option<&[Identity]>,
    ) -> Self {
        let mut rng = component_rng(seed, "world-model/weights");
        let (d_in, h, d_k) = (config.d_in(), config.d_hidden, config.d_k);
        let enc1 = Dense::init(&mut rng, d_in, h);
        let enc2 = Dense::init(&mut rng, h, h);
        let key = Dense::init(&mut rng, h, d_k);
        let query = Dense::init(&mut rng, h, d_k);
        let value = Dense::init(&mut rng, h, d_k);
        let out = Dense::init(&mut rng, d_k, 1);
        let identity_table = table_identities.map(|ids| {
            ids.iter()
                .flat_map(|&id| random_identity_vector(seed, id, config.identity_dim))
                .collect()
        });
        Self {
            enc1,
            enc2,
            key,
            query,
            value,
            out,
            identity_table,
        }
    }

    /// Every weight tensor, flattened, in a fixed order (each layer's weight then bias, then
    /// the trainable table if any).
    #[cfg(test)]
    pub fn tensors(&self) -> Vec<&[f32]> {
        let mut out = Vec::with_capacity(13);
        for layer in self.layers() {
            out.push(&layer.weight[..]);
            out.push(&layer.bias[..]);
        }
        if let Some(table) = &self.identity_table {
            out.push(&table[..]);
        }
        out
    }

    /// The weight tensors (each layer's weight then bias, then the trainable table if any),
    /// mutable (as vectors, so that a tensor can be moved out
    /// and back).
    pub fn tensors_mut(&mut self) -> Vec<&mut Vec<f32>> {
        let mut out = Vec::with_capacity(13);
        for layer in [
            &mut self.enc1,
            &mut self.enc2,
            &mut self.key,
            &mut self.query,
            &mut self.value,
            &mut self.out,
        ] {
            out.push(&mut layer.weight);
            out.push(&mut layer.bias);
        }
        if let Some(table) = &mut self.identity_table {
            out.push(table);
        }
        out
    }

    /// [`tensors_mut`](Self::tensors_mut)'s tensors, owned.
    pub fn into_tensors(self) -> Vec<Vec<f32>> {
        let mut out = Vec::with_capacity(13);
        for layer in [
            self.enc1, self.enc2, self.key, self.query, self.value, self.out,
        ] {
            out.push(layer.weight);
            out.push(layer.bias);
        }
        out.extend(self.identity_table);
        out
    }

    /// The layers in [`tensors`](Self::tensors) order.
    #[cfg(test)]
    fn layers(&self) -> [&Dense; 6] {
        [
            &self.enc1,
            &self.enc2,
            &self.key,
            &self.query,
            &self.value,
            &self.out,
        ]
    }

    /// d_k, the width of keys, queries and values.
    pub fn d_k(&self) -> usize {
        self.key.d_out
    }

    /// The bias of the logit layer.
    pub fn out_bias(&self) -> f32 {
        self.out.bias[0]
    }

    /// The trained embedding of the identity with table index `index` (random kind).
    pub fn table_row(&self, index: usize, dim: usize) -> Option<&[f32]> {
        self.identity_table
            .as_ref()
            .and_then(|t| t.get(index * dim..(index + 1) * dim))
    }

    /// The shared MLP, then K, Q/√d_k and out(V) (the value through the output layer, bias
    /// left out) for one input row.
    pub fn row_tables(&self, features: &[f32]) -> (RowTables, f32) {
        let h = self.enc2.forward(&self.enc1.forward(features, true), false);
        let key = self.key.forward(&h, false);
        let scale = 1.0 / (self.d_k() as f32).sqrt();
        let query = self
            .query
            .forward(&h, false)
            .into_iter()
            .map(|q| q * scale)
            .collect();
        let value_out = dot(&self.value.forward(&h, false), &self.out.weight);
        (RowTables { key, query }, value_out)
    }
}

/// The dot product of two equally long slices, accumulated in f64.
pub(crate) fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| f64::from(x) * f64::from(y))
        .sum::<f64>() as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dense_layer_is_x_times_w_plus_b() {
        let layer = Dense {
            d_in: 2,
            d_out: 3,
            weight: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            bias: vec![0.5, -100.0, 0.0],
        };
        assert_eq!(layer.forward(&[1.0, -1.0], false), [-2.5, -103.0, -3.0]);
        assert_eq!(layer.forward(&[1.0, -1.0], true), [0.0, 0.0, 0.0]);
        assert_eq!(layer.forward(&[0.0, 2.0], false), [8.5, -90.0, 12.0]);
    }

    #[test]
    fn the_same_seed_gives_the_same_weights() {
        let config = AttentionConfig {
            identity_dim: 4,
            d_hidden: 8,
            d_k: 8,
            ..AttentionConfig::default()
        };
        let ids = [Identity(1), Identity(2)];
        let a = Weights::init(&config, 5, Some(&ids));
        assert_eq!(a, Weights::init(&config, 5, Some(&ids)));
        assert_ne!(a, Weights::init(&config, 6, Some(&ids)));
        assert_eq!(a.identity_table.as_ref().unwrap().len(), 8);
        assert_eq!(a.enc1.weight.len(), 8 * 8);
    }
}
