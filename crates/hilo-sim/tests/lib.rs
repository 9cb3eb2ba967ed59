//! Integration tests of hilo-sim (one binary).
mod alloc_counter;
mod common;
mod contact;
mod dynamics;
mod motor;
mod safety;
mod stand;
