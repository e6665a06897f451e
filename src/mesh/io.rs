//! Reading and writing OBJ, OFF and PLY (placeholder; being written).
