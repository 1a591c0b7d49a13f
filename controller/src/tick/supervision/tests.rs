//! The checks raise each fault and stay quiet on clean readings; the reset clears them.

use super::*;
