//! `variables!`: a model's variable table and value references, declared once.

/// Declares a model's variables once: a `u32` constant per variable (its value
/// reference, equal to its position) and the table `$table` with the value references
/// filled in.
///
/// ```ignore
/// fmu::variables! {
///     pub VARIABLES;
///     TAU_MT = Variable::real("tau_MT", "N.m", "Trolley motor torque").input(0.0);
/// }
/// ```
#[macro_export]
macro_rules! variables {
    ($vis:vis $table:ident; $($(#[$doc:meta])* $id:ident = $decl:expr;)+) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms)]
        #[repr(u32)]
        enum __ValueReference { $($id),+ }
        $( $(#[$doc])* $vis const $id: u32 = __ValueReference::$id as u32; )+
        $vis const $table: &[$crate::Variable] = &[ $( ($decl).with_value_reference($id) ),+ ];
    };
}
