//! Range checks that name the key, the value, the unit and the allowed range (the builder
//! checks the rest again, in its own words).

use super::{
    EndsKind, FillKind, MAX_DENSITY, MAX_GRAVITY, MAX_STEP_FRACTION, Scene, StageKind, TrackedKind, UpdateKind,
    at_most, in_range, key_err, positive,
};
use crate::error::Result;
use crate::geometry::{MAX_LIFTERS, rpm};

/// Whole steps of `dt` in `seconds` (finite, ≥ 0, at most 2^53 steps), naming the key.
fn steps(key: &str, seconds: f64, dt: f64) -> Result<u64> {
    crate::simulation::steps_in(seconds, dt)
        .map_err(|_| key_err(key, format!("must be a finite number of seconds in [0, 2^53 × run.dt_s], got {seconds}")))
}

/// An interval in seconds: > 0 and at most 2^53 steps.
fn interval(key: &str, seconds: f64, dt: f64) -> Result<()> {
    positive(key, seconds)?;
    steps(key, seconds, dt).map(|_| ())
}

impl Scene {
    /// Range checks that name the key (the builder checks the rest again); see the
    /// [module documentation](crate::scene) and `docs/scene-reference.md` for the limits.
    pub fn validate(&self) -> Result<()> {
        super::build::check_names(self)?;
        let d = &self.drum;
        positive("drum.radius_m", d.radius_m)?;
        positive("drum.length_m", d.length_m)?;
        if !d.speed_rpm.is_finite() {
            return Err(key_err("drum.speed_rpm", format!("must be finite, got {}", d.speed_rpm)));
        }
        match (&d.lifters, d.shell.as_str()) {
            (Some(_), "smooth") => {
                return Err(key_err(
                    "drum.lifters",
                    "is given with drum.shell = \"smooth\": set shell = \"lifters\"".into(),
                ));
            }
            (Some(l), _) => {
                if !(1..=MAX_LIFTERS).contains(&l.count) {
                    return Err(key_err(
                        "drum.lifters.count",
                        format!("must lie in [1, {MAX_LIFTERS}], got {}", l.count),
                    ));
                }
                positive("drum.lifters.height_m", l.height_m)?;
                if l.height_m >= d.radius_m {
                    return Err(key_err(
                        "drum.lifters.height_m",
                        format!("must lie in (0, drum.radius_m = {}) m, got {}", d.radius_m, l.height_m),
                    ));
                }
                positive("drum.lifters.thickness_m", l.thickness_m)?;
            }
            (None, _) => {}
        }
        match (&d.mesh, d.shell.as_str()) {
            (Some(_), shell) if shell != "mesh" => {
                return Err(key_err(
                    "drum.mesh",
                    format!("is given with drum.shell = \"{shell}\": set shell = \"mesh\""),
                ));
            }
            (None, "mesh") => {
                return Err(key_err("drum.mesh", "is needed with drum.shell = \"mesh\": give [drum.mesh] file".into()));
            }
            (Some(m), _) => {
                if m.file.is_empty() {
                    return Err(key_err("drum.mesh.file", "must name an STL file".into()));
                }
                positive("drum.mesh.scale", m.scale)?;
                if !(m.feature_angle_deg > 0.0 && m.feature_angle_deg <= 180.0) {
                    return Err(key_err(
                        "drum.mesh.feature_angle_deg",
                        format!("must lie in (0, 180], got {}", m.feature_angle_deg),
                    ));
                }
            }
            (None, _) => {}
        }
        let p = &self.particles;
        if p.count == 0 {
            return Err(key_err("particles.count", "must be at least 1".into()));
        }
        positive("particles.diameter_min_m", p.diameter_min_m)?;
        positive("particles.diameter_max_m", p.diameter_max_m)?;
        if p.diameter_max_m < p.diameter_min_m {
            return Err(key_err(
                "particles.diameter_max_m",
                format!("must be >= particles.diameter_min_m = {}, got {}", p.diameter_min_m, p.diameter_max_m),
            ));
        }
        positive("particles.density_kg_m3", p.density_kg_m3)?;
        at_most("particles.density_kg_m3", p.density_kg_m3, 0.0, MAX_DENSITY, "kg/m³", "denser than any material")?;
        if let Some(s) = p.spacing_m {
            if p.fill == FillKind::Poured {
                return Err(key_err(
                    "particles.spacing_m",
                    "is the lattice's spacing: not read by fill = \"poured\"".into(),
                ));
            }
            positive("particles.spacing_m", s)?;
        }
        let r = &self.run;
        positive("run.dt_s", r.dt_s)?;
        let c = &self.contact;
        positive("contact.kn_n_per_m", c.kn_n_per_m)?;
        positive("contact.kt_n_per_m", c.kt_n_per_m)?;
        in_range("contact.damping_ratio_normal", c.damping_ratio_normal, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.damping_ratio_tangential", c.damping_ratio_tangential, 0.0, 1.0, "[0, 1)")?;
        in_range("contact.friction", c.friction, 0.0, f64::INFINITY, "[0, inf)")?;
        at_most(
            "contact.rolling_friction",
            c.rolling_friction,
            0.0,
            1.0,
            "(dimensionless)",
            "a lever arm inside the contact",
        )?;
        in_range("contact.rolling_damping_ratio", c.rolling_damping_ratio, 0.0, 1.0, "[0, 1)")?;
        positive("contact.rolling_stiffness_coefficient", c.rolling_stiffness_coefficient)?;
        self.validate_cohesion()?;
        if c.tangential_update == Some(UpdateKind::Midpoint) && r.integrator != "adams-bashforth-3" {
            return Err(key_err(
                "contact.tangential_update",
                format!(
                    "\"midpoint\" lags the springs half a step behind run.integrator = \"{}\": take \"explicit\" (or leave it unset)",
                    r.integrator
                ),
            ));
        }
        at_most("run.gravity_m_s2", r.gravity_m_s2, -MAX_GRAVITY, MAX_GRAVITY, "m/s²", "about 1000 g")?;
        positive("run.skin_m", r.skin_m)?;
        if r.steps_per_collision == Some(0) {
            return Err(key_err("run.steps_per_collision", "must be at least 1, got 0".into()));
        }
        if let Some(f) = r.max_overlap_fraction {
            at_most(
                "run.max_overlap_fraction",
                f,
                f64::MIN_POSITIVE,
                1.0,
                "(of the smaller radius)",
                "an overlap guard",
            )?;
        }
        if let Some(v) = r.impact_speed_m_s {
            positive("run.impact_speed_m_s", v)?;
        }
        if self.species.len() > crate::contact::PairTable::<crate::contact::LinearSpringDashpot>::MAX_SPECIES {
            return Err(key_err(
                "species",
                format!("at most 4095 species (a pair table's), got {}", self.species.len()),
            ));
        }
        let p = &self.particles;
        if !self.species.is_empty() && (p.shape.is_some() || p.shape_file.is_some()) {
            return Err(key_err("particles.shape", "is given with [[species]]: give each species its shape".into()));
        }
        super::shape_template("particles", &p.shape, &p.shape_file)?;
        for (k, sp) in self.species.iter().enumerate() {
            let key = |f: &str| format!("species[{k}].{f}");
            positive(&key("diameter_min_m"), sp.diameter_min_m)?;
            positive(&key("diameter_max_m"), sp.diameter_max_m)?;
            if sp.diameter_max_m < sp.diameter_min_m {
                return Err(key_err(
                    &key("diameter_max_m"),
                    format!("must be >= {} = {}, got {}", key("diameter_min_m"), sp.diameter_min_m, sp.diameter_max_m),
                ));
            }
            positive(&key("density_kg_m3"), sp.density_kg_m3)?;
            at_most(&key("density_kg_m3"), sp.density_kg_m3, 0.0, MAX_DENSITY, "kg/m³", "denser than any material")?;
            in_range(&key("volume_fraction"), sp.volume_fraction, 0.0, f64::INFINITY, "[0, inf)")?;
            super::shape_template(&format!("species[{k}]"), &sp.shape, &sp.shape_file)?;
            let name = self.species_name(k);
            if name == "wall" || self.species[..k].iter().enumerate().any(|(j, _)| self.species_name(j) == name) {
                return Err(key_err(
                    &key("name"),
                    format!("\"{name}\" is taken: names must differ and not be \"wall\""),
                ));
            }
        }
        // The smallest diameter bounds the speeds: a faster particle would cross more than a
        // tenth of it in one time step.
        let (d_min, which) = match self.species.is_empty() {
            true => (p.diameter_min_m, "particles.diameter_min_m"),
            false => {
                (self.species.iter().map(|sp| sp.diameter_min_m).fold(f64::INFINITY, f64::min), "the smallest diameter")
            }
        };
        let v_max = MAX_STEP_FRACTION * d_min / r.dt_s;
        let why = format!("at most 0.1 × {which} per run.dt_s");
        at_most("particles.initial_speed_m_s", p.initial_speed_m_s, 0.0, v_max, "m/s", &why)?;
        let rpm_max = v_max / (rpm(1.0) * d.radius_m);
        let which = if self.species.is_empty() { which } else { "the smallest species diameter" };
        let why = format!("a rim speed of at most 0.1 × {which} per run.dt_s");
        at_most("drum.speed_rpm", d.speed_rpm, -rpm_max, rpm_max, "rpm", &why)?;
        if !self.species.is_empty() && self.species.iter().all(|s| s.volume_fraction == 0.0) {
            return Err(key_err("species", "at least one species needs a volume_fraction > 0".into()));
        }
        self.validate_materials()?;
        self.validate_pairs()?;
        for (k, st) in self.stages.iter().enumerate() {
            let key = |f: &str| format!("stages[{k}].{f}");
            steps(&key("seconds"), st.seconds, r.dt_s)?;
            match st.kind {
                StageKind::Rotate => {
                    if let Some(s) = st.speed_rpm {
                        at_most(&key("speed_rpm"), s, -rpm_max, rpm_max, "rpm", &why)?;
                    }
                }
                StageKind::Settle => {
                    if st.speed_rpm.is_some() {
                        return Err(key_err(
                            &key("speed_rpm"),
                            "a settle stage stops the drum: give the speed to the next rotate stage".into(),
                        ));
                    }
                    positive(&key("energy_j_per_kg"), st.energy_j_per_kg)?;
                }
            }
        }
        self.validate_outputs()
    }

    /// The cohesion model's parameters: present when it reads them, in range.
    fn validate_cohesion(&self) -> Result<()> {
        let c = &self.contact;
        let needed = |key: &str, value: Option<f64>| {
            value.ok_or_else(|| {
                key_err(&format!("contact.{key}"), format!("is needed with contact.cohesion = \"{}\"", c.cohesion))
            })
        };
        match c.cohesion.as_str() {
            "sjkr" => {
                let kc = needed("cohesion_energy_density_j_m3", c.cohesion_energy_density_j_m3)?;
                in_range("contact.cohesion_energy_density_j_m3", kc, 0.0, f64::INFINITY, "[0, inf) J/m^3")?;
            }
            "liquid-bridge" => {
                let v = needed("liquid_bridge_volume_m3", c.liquid_bridge_volume_m3)?;
                positive("contact.liquid_bridge_volume_m3", v)?;
                let gamma = needed("surface_tension_n_m", c.surface_tension_n_m)?;
                in_range("contact.surface_tension_n_m", gamma, 0.0, f64::INFINITY, "[0, inf) N/m")?;
                let theta = c.contact_angle_rad;
                if !(0.0..=std::f64::consts::FRAC_PI_2).contains(&theta) {
                    return Err(key_err(
                        "contact.contact_angle_rad",
                        format!("must be in [0, pi/2] rad (0: perfect wetting), got {theta}"),
                    ));
                }
                let reach = (1.0 + 0.5 * theta) * v.cbrt();
                if self.run.skin_m.is_nan() || self.run.skin_m <= reach {
                    return Err(key_err(
                        "run.skin_m",
                        format!(
                            "= {} m must exceed the liquid bridge's rupture distance (1 + contact_angle_rad/2) \
                             liquid_bridge_volume_m3^(1/3) = {reach:e} m (the pairs within it must stay listed)",
                            self.run.skin_m
                        ),
                    ));
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn validate_materials(&self) -> Result<()> {
        let hertz = self.contact.normal == "hertz";
        if !hertz && !self.materials.is_empty() {
            return Err(key_err("materials", "are read by contact.normal = \"hertz\" only".into()));
        }
        for (k, m) in self.materials.iter().enumerate() {
            let key = |f: &str| format!("materials[{k}].{f}");
            if m.name.is_empty() || self.materials[..k].iter().any(|o| o.name == m.name) {
                return Err(key_err(&key("name"), format!("must be a name of its own, got \"{}\"", m.name)));
            }
            positive(&key("youngs_modulus_pa"), m.youngs_modulus_pa)?;
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return Err(key_err(&key("poisson_ratio"), format!("must lie in (-1, 0.5), got {}", m.poisson_ratio)));
            }
            if !(m.restitution > 0.0 && m.restitution <= 1.0) {
                return Err(key_err(&key("restitution"), format!("must lie in (0, 1], got {}", m.restitution)));
            }
            in_range(&key("friction"), m.friction, 0.0, f64::INFINITY, "[0, inf)")?;
        }
        let known = |key: String, name: &Option<String>, needed: bool| -> Result<()> {
            match name {
                None if needed => {
                    Err(key_err(&key, "is needed with contact.normal = \"hertz\": name a [[materials]] entry".into()))
                }
                Some(_) if !hertz => Err(key_err(&key, "is read by contact.normal = \"hertz\" only".into())),
                Some(n) if !self.materials.iter().any(|m| &m.name == n) => {
                    let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
                    Err(key_err(
                        &key,
                        format!("no [[materials]] entry is named \"{n}\"; there are: {}", names.join(", ")),
                    ))
                }
                _ => Ok(()),
            }
        };
        if self.species.is_empty() {
            known("particles.material".into(), &self.particles.material, hertz)?;
        } else if self.particles.material.is_some() {
            return Err(key_err(
                "particles.material",
                "is given with [[species]]: give each species its material".into(),
            ));
        }
        for (k, sp) in self.species.iter().enumerate() {
            known(format!("species[{k}].material"), &sp.material, hertz)?;
        }
        known("contact.wall_material".into(), &self.contact.wall_material, false)
    }

    fn validate_pairs(&self) -> Result<()> {
        let linear = self.contact.normal == "linear";
        let n = self.species.len().max(1);
        let names: Vec<String> = (0..n).map(|k| self.species_name(k)).chain(["wall".to_string()]).collect();
        for (k, pair) in self.pairs.iter().enumerate() {
            let key = |f: &str| format!("pairs[{k}].{f}");
            let known = pair.between.iter().all(|b| names.contains(b));
            if pair.between.len() != 2 || !known || pair.between.iter().all(|b| b == "wall") {
                return Err(key_err(
                    &key("between"),
                    format!("must name two of {} (not both \"wall\"), got {:?}", names.join(", "), pair.between),
                ));
            }
            if self.pairs[..k].iter().any(|o| {
                o.between.len() == 2
                    && ((o.between[0] == pair.between[0] && o.between[1] == pair.between[1])
                        || (o.between[0] == pair.between[1] && o.between[1] == pair.between[0]))
            }) {
                return Err(key_err(&key("between"), format!("{:?} has an entry already", pair.between)));
            }
            let only = |f: &str, v: Option<f64>, ok: bool, model: &str| -> Result<()> {
                match v {
                    Some(_) if !ok => Err(key_err(&key(f), format!("is read by contact.normal = \"{model}\" only"))),
                    _ => Ok(()),
                }
            };
            only("kn_n_per_m", pair.kn_n_per_m, linear, "linear")?;
            only("kt_n_per_m", pair.kt_n_per_m, linear, "linear")?;
            only("damping_ratio_normal", pair.damping_ratio_normal, linear, "linear")?;
            only("damping_ratio_tangential", pair.damping_ratio_tangential, linear, "linear")?;
            only("restitution", pair.restitution, !linear, "hertz")?;
            if let Some(v) = pair.kn_n_per_m {
                positive(&key("kn_n_per_m"), v)?;
            }
            if let Some(v) = pair.kt_n_per_m {
                positive(&key("kt_n_per_m"), v)?;
            }
            if let Some(v) = pair.damping_ratio_normal {
                in_range(&key("damping_ratio_normal"), v, 0.0, 1.0, "[0, 1)")?;
            }
            if let Some(v) = pair.damping_ratio_tangential {
                in_range(&key("damping_ratio_tangential"), v, 0.0, 1.0, "[0, 1)")?;
            }
            if let Some(v) = pair.friction {
                in_range(&key("friction"), v, 0.0, f64::INFINITY, "[0, inf)")?;
            }
            if let Some(v) = pair.restitution
                && !(v > 0.0 && v <= 1.0)
            {
                return Err(key_err(&key("restitution"), format!("must lie in (0, 1], got {v}")));
            }
        }
        Ok(())
    }

    fn validate_outputs(&self) -> Result<()> {
        let (o, dt) = (&self.output, self.run.dt_s);
        if o.dir.is_empty() {
            return Err(key_err("output.dir", "must name a directory".into()));
        }
        if let Some(v) = &o.vtk {
            interval("output.vtk.every_s", v.every_s, dt)?;
            if v.dir.is_empty() {
                return Err(key_err("output.vtk.dir", "must name a directory".into()));
            }
        }
        if let Some(c) = &o.checkpoint {
            interval("output.checkpoint.every_s", c.every_s, dt)?;
            if c.file.is_empty() || c.file.contains(['/', '\\']) || c.file == "." || c.file == ".." {
                return Err(key_err(
                    "output.checkpoint.file",
                    format!("must be a file name in output.dir, got \"{}\"", c.file),
                ));
            }
        }
        if let Some(m) = &o.mixing {
            interval("output.mixing.every_s", m.every_s, dt)?;
            if let Some(name) = &m.species
                && !(0..self.species.len().max(1)).any(|k| &self.species_name(k) == name)
            {
                let names: Vec<String> = (0..self.species.len().max(1)).map(|k| self.species_name(k)).collect();
                return Err(key_err(
                    "output.mixing.species",
                    format!("\"{name}\" is not a species; there are: {}", names.join(", ")),
                ));
            }
            if m.cell_particles == 0 {
                return Err(key_err("output.mixing.cell_particles", "must be at least 1, got 0".into()));
            }
            if m.min_per_cell < 2 {
                return Err(key_err(
                    "output.mixing.min_per_cell",
                    format!("must be at least 2, got {}", m.min_per_cell),
                ));
            }
            if !(1..=100_000).contains(&m.bins) {
                return Err(key_err("output.mixing.bins", format!("must lie in [1, 100000], got {}", m.bins)));
            }
        }
        if let Some(s) = &o.dispersion {
            interval("output.dispersion.every_s", s.every_s, dt)?;
            steps("output.dispersion.start_s", s.start_s, dt)?;
            match (s.tracked, s.pulse_m) {
                (TrackedKind::Pulse, Some([lo, hi])) => {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(key_err(
                            "output.dispersion.pulse_m",
                            format!("must be [lo, hi] m with lo < hi, got [{lo}, {hi}]"),
                        ));
                    }
                    if self.drum.ends == EndsKind::Capped && !(lo >= 0.0 && hi <= self.drum.length_m) {
                        return Err(key_err(
                            "output.dispersion.pulse_m",
                            format!("must lie in [0, drum.length_m = {}] m, got [{lo}, {hi}]", self.drum.length_m),
                        ));
                    }
                }
                (TrackedKind::Pulse, None) => {
                    return Err(key_err("output.dispersion.pulse_m", "is needed with tracked = \"pulse\"".into()));
                }
                (TrackedKind::All, Some(_)) => {
                    return Err(key_err("output.dispersion.pulse_m", "is read with tracked = \"pulse\" only".into()));
                }
                _ => {}
            }
            if s.origin_every == 0 || s.max_origins == 0 {
                let key = if s.origin_every == 0 {
                    "output.dispersion.origin_every"
                } else {
                    "output.dispersion.max_origins"
                };
                return Err(key_err(key, "must be at least 1, got 0".into()));
            }
        }
        Ok(())
    }
}
