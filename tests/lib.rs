//! Workspace-wide tests of the chapter's worked examples live in `tests/`.
