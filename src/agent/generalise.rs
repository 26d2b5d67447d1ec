//! Generalisation: schemas with the same action and shape that differ only in location values
//! become one schema with variables (docs/model.md, "Generalisation").

use super::memory::Memory;
use super::schema::SchemaId;

/// Try to form a generalised schema from `new` and the stored schemas of its shape.
pub(crate) fn generalise(mem: &mut Memory, new: SchemaId) -> Option<SchemaId> {
    let _ = (mem, new);
    None
}
