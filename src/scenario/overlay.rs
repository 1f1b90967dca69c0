//! A settings block with a named base: a `[controller]` preset or a `[random_field]` variant
//! sets some keys of the block, and a key given in the file overrides it. The block
//! deserializes into the settings struct `T` (missing keys take `T::default()`) while the
//! base's name and the keys it sets go to a small overlay `O` of options, so that "given" and
//! "not given" stay apart. Both are read in one pass over the TOML, so every error keeps its
//! key path and line/column.

use serde::de::{self, DeserializeOwned, DeserializeSeed, Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::marker::PhantomData;

/// The keys of a block that its named base sets, each an option: `None` when the file does not
/// give it.
pub trait Overlay: Default {
    /// The keys it reads: first the key that names the base, then the keys the base sets.
    const KEYS: &'static [&'static str];
    /// Reads the value of `key` (one of [`Overlay::KEYS`]) from `map`.
    fn read<'de, A: MapAccess<'de>>(&mut self, key: &str, map: &mut A) -> Result<(), A::Error>;
}

/// Declares an [`Overlay`]: a struct of `Option` fields whose names are the keys.
macro_rules! overlay {
    ($(#[$m:meta])* pub struct $name:ident { $($(#[$fm:meta])* $f:ident: $t:ty,)* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct $name {
            $($(#[$fm])* pub $f: Option<$t>,)*
        }

        impl $crate::scenario::overlay::Overlay for $name {
            const KEYS: &'static [&'static str] = &[$(stringify!($f)),*];

            fn read<'de, A: serde::de::MapAccess<'de>>(
                &mut self,
                key: &str,
                map: &mut A,
            ) -> Result<(), A::Error> {
                match key {
                    $(stringify!($f) => self.$f = Some(map.next_value()?),)*
                    _ => {
                        return Err(<A::Error as serde::de::Error>::custom(format!(
                            "`{key}` is not a key of {}",
                            stringify!($name)
                        )))
                    }
                }
                Ok(())
            }
        }
    };
}
pub(crate) use overlay;

/// A block read as the overlay `O` of its base plus the settings `T`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlaid<O, T> {
    pub overlay: O,
    pub settings: T,
}

impl<O: Overlay, T: DeserializeOwned> Overlaid<O, T> {
    /// Every key the block accepts: the base's name, `T`'s fields, then the overlay's other
    /// keys that `T` lacks.
    pub fn keys() -> Vec<&'static str> {
        all_keys(O::KEYS, struct_fields::<T>())
    }
}

fn all_keys(overlay: &[&'static str], fields: &[&'static str]) -> Vec<&'static str> {
    let (base, set) = overlay
        .split_first()
        .map_or((None, &[][..]), |(b, s)| (Some(*b), s));
    base.into_iter()
        .chain(fields.iter().copied())
        .chain(set.iter().copied().filter(|k| !fields.contains(k)))
        .collect()
}

/// The keys a derived struct `T` accepts: the field list its `Deserialize` hands to
/// `deserialize_struct` (fields marked `skip_deserializing` are not in it).
pub fn struct_fields<T: DeserializeOwned>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("field list taken"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut fields: &'static [&'static str] = &[];
    // The probe always fails once it has the list.
    let _ = T::deserialize(Probe(&mut fields));
    fields
}

impl<'de, O: Overlay, T: DeserializeOwned> Deserialize<'de> for Overlaid<O, T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(BlockVisitor(PhantomData))
    }
}

struct BlockVisitor<O, T>(PhantomData<(O, T)>);

impl<'de, O: Overlay, T: DeserializeOwned> Visitor<'de> for BlockVisitor<O, T> {
    type Value = Overlaid<O, T>;

    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("a table of settings")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        let mut overlay = O::default();
        let split = Split {
            map,
            overlay: &mut overlay,
            fields: struct_fields::<T>(),
        };
        let settings = T::deserialize(de::value::MapAccessDeserializer::new(split))?;
        Ok(Overlaid { overlay, settings })
    }
}

/// The block's map as `T` sees it: the overlay's keys are read into the overlay on the way.
struct Split<'o, A, O> {
    map: A,
    overlay: &'o mut O,
    fields: &'static [&'static str],
}

impl<'de, A: MapAccess<'de>, O: Overlay> MapAccess<'de> for Split<'_, A, O> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        let mut seed = Some(seed);
        loop {
            let key = KeySeed::<K, O> {
                seed: &mut seed,
                fields: self.fields,
                overlay: PhantomData,
            };
            match self.map.next_key_seed(key)? {
                None => return Ok(None),
                Some(Key::Overlay(k)) => self.overlay.read(k, &mut self.map)?,
                Some(Key::Field(v)) => return Ok(Some(v)),
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        self.map.next_value_seed(seed)
    }
}

enum Key<V> {
    Overlay(&'static str),
    Field(V),
}

/// Sorts one key: an overlay key, a field of `T` (handed to `T`'s own key seed), or unknown.
/// Deciding inside the underlying map's key call lets the TOML reader attach the key's
/// position and the path tracker the key's name to an unknown-key error.
struct KeySeed<'s, K, O> {
    seed: &'s mut Option<K>,
    fields: &'static [&'static str],
    overlay: PhantomData<O>,
}

impl<'de, K: DeserializeSeed<'de>, O: Overlay> DeserializeSeed<'de> for KeySeed<'_, K, O> {
    type Value = Key<K::Value>;

    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        let key = String::deserialize(d)?;
        if let Some(k) = O::KEYS.iter().find(|k| **k == key) {
            return Ok(Key::Overlay(k));
        }
        if !self.fields.contains(&key.as_str()) {
            let expected: Vec<String> = all_keys(O::KEYS, self.fields)
                .iter()
                .map(|k| format!("`{k}`"))
                .collect();
            return Err(de::Error::custom(format!(
                "unknown field `{key}`, expected one of {}",
                expected.join(", ")
            )));
        }
        // `Split` returns after the first field key, so the seed is still there.
        let seed = self
            .seed
            .take()
            .ok_or_else(|| de::Error::custom("key seed used twice"))?;
        seed.deserialize(de::IntoDeserializer::<D::Error>::into_deserializer(key))
            .map(Key::Field)
    }
}
