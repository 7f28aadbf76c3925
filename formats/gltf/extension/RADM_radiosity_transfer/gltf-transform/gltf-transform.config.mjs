// The gltf-transform CLI's config file for RADM_radiosity_transfer (`--config` this file):
// every extension the CLI knows, plus this one. The CLI replaces its extension list with the
// config's (Object.assign in @gltf-transform/cli's config.js), hence ALL_EXTENSIONS here.
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { RADMRadiosityTransfer } from './index.js';

export default {
  extensions: [...ALL_EXTENSIONS, RADMRadiosityTransfer],
};
