//! [`config_struct!`]: one definition per config table gives the serde struct (defaults for
//! every field, unknown keys rejected), its `Default`, the key docs `hilo config` prints (the
//! fields' doc comments) and the range checks of its numeric fields, so a field's type, default,
//! source, doc and allowed range are written once, side by side.

/// Defines a config table:
///
/// ```
/// hilo_tasks::config_struct! {
///     /// Command ranges.
///     pub struct Commands {
///         /// Forward velocity, m/s.
///         pub speed: f64 = 1.0, range 0.0..=5.0;
///         /// Seconds between resamples.
///         pub resample_s: f64 = 10.0, range 0.02..=3600.0;
///         /// A field without a range.
///         pub zero_below: [f64; 2] = [0.0, 0.2];
///     }
/// }
/// let c = Commands::default();
/// assert_eq!(c.speed, 1.0);
/// assert!(Commands { speed: 9.0, ..c.clone() }.check_ranges("commands").unwrap_err().to_string().contains("commands.speed"));
/// assert_eq!(Commands::FIELD_DOCS[1], ("resample_s", " Seconds between resamples."));
/// ```
#[macro_export]
macro_rules! config_struct {
    (
        $(#[doc = $sdoc:literal])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])+
                pub $field:ident : $ty:ty = $default:expr $(, range $lo:literal ..= $hi:literal)? ;
            )*
        }
    ) => {
        $(#[doc = $sdoc])*
        #[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct $name {
            $( $(#[doc = $doc])+ pub $field: $ty, )*
        }

        impl Default for $name {
            fn default() -> Self {
                $name { $( $field: $default, )* }
            }
        }

        impl $name {
            /// `(key, doc)` of every field, in declaration order (doc comments as written).
            pub const FIELD_DOCS: &'static [(&'static str, &'static str)] = &[ $( (stringify!($field), concat!($($doc),+)) ),* ];

            /// Checks the declared ranges; the error names `<prefix>.<field>` and the range.
            pub fn check_ranges(&self, prefix: &str) -> Result<(), $crate::TaskError> {
                $( $(
                    let x = self.$field as f64;
                    if !(x >= ($lo as f64) && x <= ($hi as f64)) {
                        let key = if prefix.is_empty() { stringify!($field).to_string() } else { format!("{prefix}.{}", stringify!($field)) };
                        return Err($crate::TaskError::Invalid(format!("{key} {x} is outside [{}, {}]", $lo, $hi)));
                    }
                )? )*
                Ok(())
            }
        }
    };
}

/// `(prefix.key, doc)` of `docs`, trimmed (`prefix` empty: the keys as they are).
pub fn prefixed(prefix: &str, docs: &[(&str, &str)]) -> Vec<(String, String)> {
    docs.iter().map(|(k, d)| (if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") }, d.trim().to_string())).collect()
}

/// Checks that `r` is an interval `[lo, hi]` with lo ≤ hi inside ±`bound`; the error names `key`.
pub fn check_interval(key: &str, r: [f64; 2], bound: f64) -> Result<(), crate::TaskError> {
    if r[0] <= r[1] && r[0].abs() <= bound && r[1].abs() <= bound {
        Ok(())
    } else {
        Err(crate::TaskError::Invalid(format!("{key} {r:?} must be [lo, hi] with lo <= hi within ±{bound}")))
    }
}
