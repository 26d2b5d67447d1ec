//! The checked model: imports resolved, names resolved, types and ranges checked.
