//! Fixed-length arrays in input files read strictly: serde's own `[T; N]` takes the first N
//! elements of a longer array and drops the rest without a word, so a file's `[1, 2, 99]` for
//! a pair would fly as `[1, 2]`. These readers refuse any other length, naming it.

use serde::de::{Deserialize, Deserializer, Error};

/// `#[serde(deserialize_with = "crate::model::arrays::exact")]` for a `[T; N]` field.
pub fn exact<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v = Vec::<T>::deserialize(d)?;
    let n = v.len();
    v.try_into()
        .map_err(|_| D::Error::custom(format!("expected an array of {N} elements, got {n}")))
}

/// [`exact`] for an `Option<[T; N]>` field (absent or `[..]` of exactly N).
pub fn exact_opt<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct Exact<T, const N: usize>([T; N]);
    impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            exact(d).map(Exact)
        }
    }
    Ok(Option::<Exact<T, N>>::deserialize(d)?.map(|e| e.0))
}

#[cfg(test)]
mod tests {
    #[derive(Debug, serde::Deserialize)]
    struct Pair {
        #[serde(deserialize_with = "super::exact")]
        p: [u32; 2],
        #[serde(default, deserialize_with = "super::exact_opt")]
        q: Option<[f64; 2]>,
    }

    #[test]
    fn a_pair_of_any_other_length_is_refused_naming_the_length() {
        let ok: Pair = toml::from_str("p = [1, 2]\nq = [0.5, 1]").unwrap();
        assert_eq!((ok.p, ok.q), ([1, 2], Some([0.5, 1.0])));
        let none: Pair = toml::from_str("p = [1, 2]").unwrap();
        assert_eq!(none.q, None);
        for bad in ["p = [1, 2, 99]", "p = [1]", "p = [1, 2]\nq = [1, 2, 3]"] {
            let e = toml::from_str::<Pair>(bad).unwrap_err().to_string();
            assert!(e.contains("expected an array of 2 elements"), "{bad}: {e}");
        }
    }
}
