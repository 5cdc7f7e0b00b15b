//! Interval uncertainty quantification (model.md §5).
