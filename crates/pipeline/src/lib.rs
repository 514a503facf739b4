//! The cvdt pipeline: composes the stages (initial mesh, CCVDT, local flips, LOCAL baseline) from a serde/RON `Config`.
