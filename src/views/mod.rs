//! What a camera did not see (SPEC §10): each camera's depth image, built once on the CPU
//! and handed to every scorer for the occlusion test ([`depth`]), and completion, the
//! prediction of a view's unseen side by method — box, cylinder, prism, mirror symmetry —
//! judged against those images ([`complete`]).

pub mod complete;
pub mod depth;

pub use complete::Completion;
pub use depth::Views;
