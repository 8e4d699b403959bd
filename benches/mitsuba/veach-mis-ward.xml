<?xml version="1.0" encoding="utf-8"?>
<!--
Mitsuba 3 twin of assets/veach-mis/scene.toml itself: four analytic sphere lights,
Ward plates (the ward_veach plugin of benches/mitsuba/ward.py: register it before
loading), box filter, direct 1 + 1 (power heuristic).
Written by benches/mitsuba/make_scenes.py; do not edit.
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="seed" value="0"/>
    <default name="sampler" value="independent"/>
    <default name="width" value="320"/>
    <default name="height" value="240"/>
    <default name="ward_warp" value="concentric"/>
    <integrator type="direct">
        <integer name="emitter_samples" value="1"/>
        <integer name="bsdf_samples" value="1"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="28"/>
        <string name="fov_axis" value="y"/>
        <transform name="to_world">
            <lookat origin="0, 2, 15" target="0, -2, 2.5" up="0, 1, 0"/>
        </transform>
        <sampler type="$sampler">
            <integer name="sample_count" value="$spp"/>
            <integer name="seed" value="$seed"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="twosided" id="backdrop">
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.1, 0.1, 0.1"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="plate_a020">
        <bsdf type="ward_veach">
            <float name="alpha" value="0.2"/>
            <float name="rho_d" value="0.05"/>
            <float name="rho_s" value="0.8"/>
            <string name="warp" value="$ward_warp"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="plate_a005">
        <bsdf type="ward_veach">
            <float name="alpha" value="0.05"/>
            <float name="rho_d" value="0.05"/>
            <float name="rho_s" value="0.8"/>
            <string name="warp" value="$ward_warp"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="plate_a001">
        <bsdf type="ward_veach">
            <float name="alpha" value="0.01"/>
            <float name="rho_d" value="0.05"/>
            <float name="rho_s" value="0.8"/>
            <string name="warp" value="$ward_warp"/>
        </bsdf>
    </bsdf>
    <bsdf type="twosided" id="plate_a0005">
        <bsdf type="ward_veach">
            <float name="alpha" value="0.005"/>
            <float name="rho_d" value="0.05"/>
            <float name="rho_s" value="0.8"/>
            <string name="warp" value="$ward_warp"/>
        </bsdf>
    </bsdf>
    <bsdf type="diffuse" id="emitter_black">
        <rgb name="reflectance" value="0"/>
    </bsdf>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad0_backdrop.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="backdrop"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad1_backdrop.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="backdrop"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad2_plate_a020.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="plate_a020"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad3_plate_a005.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="plate_a005"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad4_plate_a001.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="plate_a001"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="meshes/mis_quad5_plate_a0005.obj"/>
        <boolean name="face_normals" value="true"/>
        <ref id="plate_a0005"/>
    </shape>
    <shape type="sphere">
        <point name="center" value="-3.75, 0, 0"/>
        <float name="radius" value="0.03"/>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="1125.79093, 1125.79093, 1125.79093"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" value="-1.25, 0, 0"/>
        <float name="radius" value="0.1"/>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="101.321184, 101.321184, 101.321184"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" value="1.25, 0, 0"/>
        <float name="radius" value="0.3"/>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="11.2579093, 11.2579093, 11.2579093"/>
        </emitter>
    </shape>
    <shape type="sphere">
        <point name="center" value="3.75, 0, 0"/>
        <float name="radius" value="0.9"/>
        <ref id="emitter_black"/>
        <emitter type="area">
            <rgb name="radiance" value="1.25087881, 1.25087881, 1.25087881"/>
        </emitter>
    </shape>
</scene>
