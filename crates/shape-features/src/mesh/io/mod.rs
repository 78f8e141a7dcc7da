//! Reading and writing OFF, OBJ and PLY files.

mod obj;
mod off;
mod ply;

pub use obj::*;
pub use off::*;
pub use ply::*;
