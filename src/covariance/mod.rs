//! Stationary covariances: Lyapunov solvers.

/// Instruction-set level the Lyapunov kernels run at (detected once per
/// solver).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Simd {
    /// The x86-64 baseline (SSE2), or any other architecture.
    Baseline,
    /// AVX2: 256-bit vectors.
    Avx2,
    /// AVX-512F (with AVX2): 512-bit vectors where the compiler finds them.
    Avx512,
}

impl Simd {
    /// The best level this CPU supports.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn detect() -> Self {
        if std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx2")
        {
            Simd::Avx512
        } else if std::arch::is_x86_feature_detected!("avx2") {
            Simd::Avx2
        } else {
            Simd::Baseline
        }
    }

    /// The best level this CPU supports.
    #[cfg(not(target_arch = "x86_64"))]
    pub(crate) fn detect() -> Self {
        Simd::Baseline
    }
}

/// Defines `fn $name(simd: Simd, args…)` running `body` compiled for the
/// baseline target, with AVX2, or with AVX-512F enabled, as `simd` says
/// (the same source; everything the body calls is `#[inline(always)]`, so
/// it is all compiled for the chosen instruction set). Inside the body the
/// const `AVX2` is true at the two upper levels (it selects hand-written
/// AVX2 kernels). No FMA is enabled, and no reduction depends on the vector
/// width, so all levels give bit-identical results.
macro_rules! multiversioned {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$meta])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name(simd: $crate::covariance::Simd, $($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn imp<const AVX2: bool>($($arg: $ty),*) $(-> $ret)? $body
            #[inline(never)]
            fn imp_baseline($($arg: $ty),*) $(-> $ret)? {
                imp::<false>($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            #[inline(never)]
            fn imp_avx2($($arg: $ty),*) $(-> $ret)? {
                imp::<true>($($arg),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2,avx512f")]
            #[inline(never)]
            fn imp_avx512($($arg: $ty),*) $(-> $ret)? {
                imp::<true>($($arg),*)
            }
            match simd {
                // SAFETY: the upper levels are only ever produced by
                // `Simd::detect`, after run-time detection of the features.
                #[cfg(target_arch = "x86_64")]
                $crate::covariance::Simd::Avx512 => unsafe { imp_avx512($($arg),*) },
                #[cfg(target_arch = "x86_64")]
                $crate::covariance::Simd::Avx2 => unsafe { imp_avx2($($arg),*) },
                _ => imp_baseline($($arg),*),
            }
        }
    };
}

pub mod closed_form;
pub mod coupled;
pub mod kinematic;
pub mod lyapunov;
pub mod shifted;
pub mod small;
pub mod structured;
