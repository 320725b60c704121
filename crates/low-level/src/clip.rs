//! Global gradient-norm clipping, as PyTorch's `clip_grad_norm_`.
//!
//! burn 0.22's `GradientClippingConfig::Norm` clips each parameter tensor's gradient to the
//! norm on its own, inside the optimizer; PPO clips the norm of all gradients taken together,
//! so the direction of the full gradient is kept. This module does that between `backward`
//! and the optimizer step.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;

/// Collects the squared L2 norm of every parameter's gradient.
struct SquaredNorms<'a> {
    grads: &'a GradientsParams,
    norms: Vec<Tensor<1>>,
}

impl ModuleVisitor for SquaredNorms<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(grad) = self.grads.get::<D>(param.id) {
            self.norms.push(grad.square().sum());
        }
    }
}

/// Multiplies every parameter's gradient by `factor`.
struct Scale<'a> {
    grads: &'a mut GradientsParams,
    factor: f32,
}

impl ModuleVisitor for Scale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(grad) = self.grads.remove::<D>(param.id) {
            self.grads
                .register::<D>(param.id, grad.mul_scalar(self.factor));
        }
    }
}

/// The global L2 norm of `module`'s gradients in `grads`.
pub(crate) fn global_norm<M: Module>(module: &M, grads: &GradientsParams) -> f64 {
    let mut visitor = SquaredNorms {
        grads,
        norms: Vec::new(),
    };
    module.visit(&mut visitor);
    if visitor.norms.is_empty() {
        return 0.0;
    }
    let total = Tensor::cat(visitor.norms, 0).sum().into_scalar::<f32>();
    f64::from(total).sqrt()
}

/// Scales `grads` so their global norm is at most `max_norm` (factor max_norm / (norm + 1e-6)
/// when above, as PyTorch does), and returns the norm before clipping.
pub(crate) fn clip_global_norm<M: Module>(
    module: &M,
    grads: &mut GradientsParams,
    max_norm: f64,
) -> f64 {
    let norm = global_norm(module, grads);
    if norm > max_norm {
        let mut visitor = Scale {
            grads,
            factor: (max_norm / (norm + 1e-6)) as f32,
        };
        module.visit(&mut visitor);
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::tensor::{Device, TensorData};

    #[test]
    fn clipping_scales_all_gradients_to_the_global_norm() {
        let device = Device::flex().autodiff();
        let layer = LinearConfig::new(3, 2).init(&device);
        let x = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 2.0, 3.0], [1, 3]), &device);
        let loss = layer.forward(x).sum().mul_scalar(10.0);
        let mut grads = GradientsParams::from_grads(loss.backward(), &layer);
        // dL/dW[i][j] = 10·x_i, dL/db_j = 10: norm² = 100·(2·14 + 2) = 3000.
        let before = global_norm(&layer, &grads);
        assert!((before - 3000f64.sqrt()).abs() < 1e-3, "{before}");
        let reported = clip_global_norm(&layer, &mut grads, 0.5);
        assert_eq!(reported, before);
        let after = global_norm(&layer, &grads);
        assert!((after - 0.5).abs() < 1e-4, "{after}");
        // Below the threshold nothing changes.
        assert_eq!(clip_global_norm(&layer, &mut grads, 10.0), after);
        assert!((global_norm(&layer, &grads) - after).abs() < 1e-9);
    }
}
